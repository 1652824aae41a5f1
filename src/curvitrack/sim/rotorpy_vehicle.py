"""A simulated UAV that is not ours: rotorpy's ``Multirotor`` flown by rotorpy's ``SE3Control``.

:class:`RotorpyVehicle` implements :class:`~curvitrack.sim.vehicle.SimulatedVehicle` on rotorpy
(University of Pennsylvania, PyPI ``rotorpy``, the optional extra ``curvitrack[crosscheck]``),
so the autopilot can be cross-checked on a plant and controller written by others. The vehicle's
numbers are ours (:mod:`curvitrack.sim.rotorpy_config`). rotorpy is imported when a vehicle is
built, never when curvitrack is; without it, building one raises
:class:`~curvitrack.errors.InputError`.

Frames: rotorpy's world frame has z up (its gravity is -g e3) and its body frame x forward, y
left, z up (thrust along body +z, rotors at (+x, +y) front-left), its attitude the unit
quaternion (x, y, z, w) of R_wb (body to world), its yaw CCW about +z from +x: our world ENU and
body frames, no conversion.

The reference: ``SE3Control`` tracks a full state (the flat outputs position, velocity,
acceleration, yaw, yaw rate). A command's reference is held as an anchor sample ``(t_a, p, v,
a, psi, r)`` and extrapolated at constant acceleration to each step's time t:

    x(t) = p + v (t - t_a) + a (t - t_a)^2 / 2,   x_dot(t) = v + a (t - t_a),   x_ddot = a,
    yaw(t) = psi + r (t - t_a),                    yaw_dot = r

(jerk and snap 0: SE3Control does not use them). ``RotorpyConfig.reference`` chooses the anchor:

* ``"velocity"`` (the default; how MRS flies a velocity reference): every command is
  integrated. The anchor is the commanded velocity and heading rate, acceleration 0, at the
  reference's own position and yaw at the command's time (at the first command, the vehicle's
  position and heading), so the reference position is the integral of the commanded velocity
  and the yaw the integral of the heading-rate command. The acceleration is 0 because between
  two commands the reference is exactly that straight line at the held velocity (x_ddot = 0 is
  its true second derivative); the command's change over a period, the alternative, is a
  backward difference that arrives a period late, scales with the command rate (a 1 m/s step
  at 20 Hz would ask 20 m/s^2 for 50 ms, a tilt the attitude loop cannot reach in that time),
  and multiplies the odometry noise that the autopilot's position feedback puts in the command
  by the rate. The plan's acceleration reaches the vehicle through the command anyway (c = v +
  lag a, :mod:`curvitrack.control.tracking`). SE3Control has no integral term; the autopilot's
  feedback on the vehicle's deviation from the plan, inside the command, moves the integrated
  reference until the UAV is on the plan: the loop's integral action.
* ``"full-state"``: a command with the plan's sample (:class:`~curvitrack.control.plan.
  PlanSample`) makes it the anchor: between commands the tracker holds the plan's trajectory,
  not a point, and the command's velocity (with the autopilot's feedback) is not used, so the
  drag's steady offset stays (docs/simulator.md, "Cross-check on rotorpy"). A command without
  one (e.g. braking) is integrated as in ``"velocity"``.

Before the first command the vehicle holds its start: position, velocity, heading, zero
acceleration.

Stepping: :meth:`RotorpyVehicle.advance` runs SE3Control and ``Multirotor.step`` (rotorpy's
``solve_ivp`` integration with the command held) every ``RotorpyConfig.step``, a last shorter
step landing on the requested time. rotorpy's step is interpreted Python; the arithmetic here
is a few vector operations per step beside it, so it is not compiled.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from curvitrack.checks import as_finite, first_non_finite
from curvitrack.configbase import require_finite
from curvitrack.control.plan import PlanSample
from curvitrack.control.uav_model import ACCELERATION, N_STATES, POSITION, VELOCITY, UavState
from curvitrack.errors import InputError
from curvitrack.geometry import wrap_to_pi
from curvitrack.sim.quadrotor_config import UAVSimConfig
from curvitrack.sim.rotorpy_config import RotorpyConfig, rotorpy_parameters
from curvitrack.sim.vehicle import VehicleStart
from curvitrack.sim.vehicle_inputs import checked_command, checked_until

#: how to get rotorpy
INSTALL_HINT = "pip install 'curvitrack[crosscheck]'"
#: rotorpy's control abstraction: SE3Control's rotor speeds go to the plant unchanged
_ABSTRACTION = "cmd_motor_speeds"
#: the smallest cos(pitch) of the ZYX heading rate (the heading is undefined at +-90 deg pitch)
_MIN_COS_PITCH = 1e-6
#: a remainder this much longer than a step is still one step (no sliver step from rounding)
_STEP_TOLERANCE = 1e-9


def _rotorpy_classes() -> tuple[Any, Any]:
    """rotorpy's ``Multirotor`` and ``SE3Control`` (InputError when rotorpy is missing)."""
    try:
        from rotorpy.controllers.quadrotor_control import SE3Control
        from rotorpy.vehicles.multirotor import Multirotor
    except ImportError as error:
        raise InputError(
            f"the rotorpy vehicle needs rotorpy, which is not installed ({error}): {INSTALL_HINT}"
        ) from None
    return Multirotor, SE3Control


def _checked_sample(reference: PlanSample) -> PlanSample:
    """``reference`` with its vectors checked (InputError naming a bad field)."""
    return PlanSample(
        t=require_finite("reference.t", reference.t),
        position=as_finite("reference.position", reference.position, (3,)).copy(),
        velocity=as_finite("reference.velocity", reference.velocity, (3,)).copy(),
        acceleration=as_finite("reference.acceleration", reference.acceleration, (3,)).copy(),
        heading=require_finite("reference.heading", reference.heading),
        heading_rate=require_finite("reference.heading_rate", reference.heading_rate),
    )


def extrapolate(anchor: PlanSample, t: float) -> PlanSample:
    """The anchor sample carried to ``t`` [s] at constant acceleration and heading rate (module
    docstring)."""
    dt = t - anchor.t
    return PlanSample(
        t=t,
        position=anchor.position + dt * anchor.velocity + 0.5 * dt * dt * anchor.acceleration,
        velocity=anchor.velocity + dt * anchor.acceleration,
        acceleration=anchor.acceleration.copy(),
        heading=anchor.heading + dt * anchor.heading_rate,
        heading_rate=anchor.heading_rate,
    )


def _flat_output(sample: PlanSample) -> dict[str, Any]:
    """SE3Control's flat outputs of a sample (jerk and snap 0)."""
    zero = np.zeros(3)
    return {
        "x": sample.position,
        "x_dot": sample.velocity,
        "x_ddot": sample.acceleration,
        "x_dddot": zero,
        "x_ddddot": zero.copy(),
        "yaw": sample.heading,
        "yaw_dot": sample.heading_rate,
    }


def _heading_rate(rotation: NDArray[np.float64], body_rates: NDArray[np.float64]) -> float:
    """ZYX yaw rate [rad/s]: (q sin(roll) + r cos(roll)) / cos(pitch), body rates (p, q, r)."""
    roll = math.atan2(rotation[2, 1], rotation[2, 2])
    cos_pitch = max(math.hypot(rotation[2, 1], rotation[2, 2]), _MIN_COS_PITCH)
    return (body_rates[1] * math.sin(roll) + body_rates[2] * math.cos(roll)) / cos_pitch


class RotorpyVehicle:
    """rotorpy's plant and SE(3) controller behind the vehicle protocol (module docstring).

    Args:
        uav: our plant and controller configs, whose numbers rotorpy gets
            (:func:`~curvitrack.sim.rotorpy_config.rotorpy_parameters`; default: T650 class).
        config: the rotorpy settings (the reference mode, top rotor speed, step).
        start: where it starts (level, rotors at hover speed).

    Raises:
        InputError: rotorpy is not installed.
    """

    def __init__(
        self,
        uav: UAVSimConfig | None = None,
        config: RotorpyConfig | None = None,
        start: VehicleStart | None = None,
    ) -> None:
        multirotor_class, controller_class = _rotorpy_classes()
        self.config = config or RotorpyConfig()
        self.parameters = rotorpy_parameters(uav, self.config)
        p = self.parameters
        at = start or VehicleStart()
        self._state: dict[str, NDArray[np.float64]] = {
            "x": at.position.copy(),
            "v": at.velocity.copy(),
            "q": Rotation.from_euler("z", at.heading).as_quat(),  # (x, y, z, w)
            "w": np.zeros(3),
            "wind": np.zeros(3),
            "rotor_speeds": np.full(len(p.rotor_positions), p.hover_rotor_speed),
        }
        quad_params = p.quad_params()
        self._plant = multirotor_class(
            quad_params, initial_state=self._state, control_abstraction=_ABSTRACTION, aero=True
        )
        self._controller = controller_class(quad_params)
        # SE3Control fixes its position gains in its constructor: ours replace them
        self._controller.kp_pos = p.position_gains.copy()
        self._controller.kd_pos = p.velocity_gains.copy()
        self._time = 0.0
        self._command_time = -math.inf
        self._heading = at.heading
        self._heading_rate = 0.0
        self._heading_acceleration = 0.0
        self._acceleration = np.zeros(3)
        self._anchor = PlanSample(
            0.0, at.position.copy(), at.velocity.copy(), np.zeros(3), at.heading, 0.0
        )

    # ----------------------------------------------------------------- the protocol
    @property
    def time(self) -> float:
        """The vehicle's simulated time [s]."""
        return self._time

    @property
    def position(self) -> NDArray[np.float64]:
        """(3,) position [m], world ENU."""
        return self._state["x"].copy()

    @property
    def velocity(self) -> NDArray[np.float64]:
        """(3,) velocity [m/s], world ENU."""
        return self._state["v"].copy()

    @property
    def rotation(self) -> NDArray[np.float64]:
        """(3, 3) attitude R_wb (body to world)."""
        return Rotation.from_quat(self._state["q"]).as_matrix()

    @property
    def body_rates(self) -> NDArray[np.float64]:
        """(3,) body angular rates [rad/s]."""
        return self._state["w"].copy()

    @property
    def rotor_speeds(self) -> NDArray[np.float64]:
        """(4,) rotor speeds [rad/s], our rotor order."""
        return self._state["rotor_speeds"].copy()

    def reference(self, t: float) -> PlanSample:
        """The full-state reference the controller tracks at ``t`` [s] (module docstring)."""
        return extrapolate(self._anchor, t)

    def command(
        self,
        t: float,
        velocity: ArrayLike,
        heading_rate: float,
        reference: PlanSample | None = None,
    ) -> None:
        """The autopilot's command at ``t`` [s]: the world velocity (3,) [m/s] and heading rate
        [rad/s], integrated; with ``RotorpyConfig.reference`` "full-state", the plan's sample
        ``reference`` instead when there is one (module docstring). The sample is checked in
        both modes: a bad one is the autopilot's error.

        Raises:
            InputError: a value that is not finite, a wrong shape, or ``t`` before the previous
                command's time.
        """
        time, target, rate = checked_command(t, self._command_time, velocity, heading_rate)
        sample = None if reference is None else _checked_sample(reference)
        if sample is not None and self.config.reference == "full-state":
            self._anchor = sample
        else:
            self._anchor = self._integrating(time, target, rate)
        self._command_time = time

    def _integrating(self, t: float, velocity: NDArray[np.float64], rate: float) -> PlanSample:
        """The anchor of a velocity command at ``t`` [s] (module docstring): from the vehicle's
        position and heading at the first command, else from the reference's at ``t``."""
        if self._command_time == -math.inf:
            position, heading = self.position, self._heading
        else:
            here = self.reference(t)
            position, heading = here.position, here.heading
        return PlanSample(t, position, velocity, np.zeros(3), heading, rate)

    def advance(self, until_t: float) -> None:
        """Step controller and plant to ``until_t`` [s] (module docstring).

        Raises:
            InputError: ``until_t`` is not finite or before :attr:`time`; rotorpy's state stops
                being finite (the vehicle keeps the last finite state).
        """
        until_t = checked_until(until_t, self._time, _STEP_TOLERANCE)
        step = self.config.step
        while until_t - self._time > _STEP_TOLERANCE * step:
            remaining = until_t - self._time
            last = remaining <= step * (1.0 + _STEP_TOLERANCE)
            self._step(remaining if last else step)
            if last:
                self._time = until_t

    def _step(self, dt: float) -> None:
        """One controller update and one plant step of ``dt`` [s]."""
        state = self._state
        flat = _flat_output(self.reference(self._time))
        control = self._controller.update(self._time, state, flat)
        new = self._plant.step(state, control, dt)
        for key in ("x", "v", "q", "w"):
            bad = first_non_finite(np.asarray(new[key], dtype=float))
            if bad >= 0:
                raise InputError(f"rotorpy's state {key} is not finite at t = {self._time} s")
        rotation = Rotation.from_quat(new["q"]).as_matrix()
        raw = math.atan2(rotation[1, 0], rotation[0, 0])
        rate = _heading_rate(rotation, new["w"])
        self._acceleration = (new["v"] - state["v"]) / dt
        self._heading += float(wrap_to_pi(raw - self._heading))
        self._heading_acceleration = (rate - self._heading_rate) / dt
        self._heading_rate = rate
        self._state = new
        self._time += dt

    def mpc_state(self) -> NDArray[np.float64]:
        """The true state (12,) in the MPC's layout (:class:`~curvitrack.control.uav_model.
        UavState`): accelerations are the velocity's difference over the last step, the heading
        continuous, its acceleration the heading rate's difference over the last step."""
        out = np.empty(N_STATES)
        out[POSITION[:3]] = self._state["x"]
        out[VELOCITY[:3]] = self._state["v"]
        out[ACCELERATION[:3]] = self._acceleration
        out[UavState.HEADING] = self._heading
        out[UavState.HEADING_RATE] = self._heading_rate
        out[UavState.HEADING_ACC] = self._heading_acceleration
        return out
