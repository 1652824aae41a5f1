"""The compiled kernels (curvitrack.compiled): the cache rule they rely on, and that compiled and
interpreted runs agree."""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import subprocess
import sys

import numba
import numpy as np
import pytest

import curvitrack

#: a short flight through plant and inner loop; prints the final MPC state as JSON
_FLIGHT = """
import json
from curvitrack.sim.uav_simulator import UAVSimulator
from curvitrack.sim.vehicle import VehicleStart
sim = UAVSimulator(start=VehicleStart.at(position=(0.0, 0.0, 5.0), velocity=(2.0, 0.0, 0.0)))
for k in range(40):
    t = 0.05 * k
    sim.command(t, (3.0, 1.0 - 0.05 * k, 0.5), 0.3)
    sim.advance(t + 0.05)
print(json.dumps(sim.mpc_state().tolist()))
"""


def _dispatchers(module: object) -> dict[str, numba.core.registry.CPUDispatcher]:
    return {
        name: value
        for name, value in vars(module).items()
        if isinstance(value, numba.core.registry.CPUDispatcher)
    }


@pytest.mark.skipif(
    bool(numba.config.DISABLE_JIT), reason="NUMBA_DISABLE_JIT=1: no compiled function to inspect"
)
def test_compiled_functions_call_compiled_functions_of_their_own_module_only():
    # numba checks a cached function against its own source file only: a kernel calling a
    # kernel of another module would keep running that module's old code after an edit.
    checked = 0
    for info in pkgutil.walk_packages(curvitrack.__path__, "curvitrack."):
        if info.name.startswith("curvitrack.ros."):
            continue  # needs ROS 1; it compiles nothing
        module = importlib.import_module(info.name)
        for name, dispatcher in _dispatchers(module).items():
            if dispatcher.py_func.__module__ != info.name:
                continue  # imported here, checked in its own module
            checked += 1
            code, namespace = dispatcher.py_func.__code__, dispatcher.py_func.__globals__
            for called in code.co_names:
                target = namespace.get(called)
                if isinstance(target, numba.core.registry.CPUDispatcher):
                    assert target.py_func.__module__ == info.name, (
                        f"{info.name}.{name} calls {target.py_func.__module__}.{called}"
                    )
    assert checked >= 10  # the UAV's kernels at least


def test_compiled_and_interpreted_flights_agree():
    def flight(disable_jit: str) -> np.ndarray:
        env = os.environ | {"NUMBA_DISABLE_JIT": disable_jit}
        done = subprocess.run(
            [sys.executable, "-c", _FLIGHT], env=env, capture_output=True, text=True, check=True
        )
        return np.array(json.loads(done.stdout))

    compiled, interpreted = flight("0"), flight("1")
    assert np.isfinite(compiled).all()
    assert np.allclose(compiled, interpreted, rtol=0.0, atol=1e-9)
