"""ROS message conversions and the ROS commands' errors; no ROS install needed."""

import math
import subprocess
import sys
from types import SimpleNamespace as Msg

import numpy as np
import pytest
from tests.ros_harness import free_port

from curvitrack.cli import main
from curvitrack.control.uav_model import UavState
from curvitrack.geometry import quaternion_from_euler_zyx
from curvitrack.io.ros_messages import odometry_fields
from curvitrack.ros.convert import OdometryState, deck_measurement
from curvitrack.sim.uav_simulator import UAVSimulator
from curvitrack.sim.vehicle import VehicleStart


def _stamp(t):
    secs = math.floor(t)
    return Msg(secs=secs, nsecs=round((t - secs) * 1e9))


def _vec(values):
    x, y, z = values
    return Msg(x=x, y=y, z=z)


def _quaternion(q):
    return Msg(**dict(zip("xyzw", q, strict=True)))


def _odometry(t, quad):
    q, v, w = odometry_fields(quad.position, quad.rotation, quad.velocity, quad.body_rates)
    return Msg(
        header=Msg(stamp=_stamp(t), frame_id="world"),
        pose=Msg(pose=Msg(position=_vec(quad.position), orientation=_quaternion(q))),
        twist=Msg(twist=Msg(linear=_vec(v), angular=_vec(w))),
    )


def test_odometry_gives_the_mpc_state_of_the_simulated_uav():
    """Position, velocity, heading and heading rate as the simulator's own MPC state; the
    acceleration is the difference of the last two velocities."""
    uav = UAVSimulator(start=VehicleStart.at(position=(1.0, 2.0, 3.0), heading=3.0))
    odometry, previous = OdometryState(), None
    for k in range(1, 80):
        uav.command(0.0, (2.0, -1.0, 0.5), 0.4)  # a turning climb: tilt, heading through pi
        uav.advance(k * 0.025)
        state = odometry.update(_odometry(k * 0.025, uav.quadrotor.state))
        truth = uav.mpc_state()
        moved = [UavState.X, UavState.Y, UavState.Z, UavState.VX, UavState.VY, UavState.VZ]
        np.testing.assert_allclose(state[moved], truth[moved], atol=1e-9)
        np.testing.assert_allclose(state[UavState.HEADING_RATE], truth[UavState.HEADING_RATE],
                                   atol=1e-9)  # fmt: skip
        heading_error = math.remainder(state[UavState.HEADING] - truth[UavState.HEADING], math.tau)
        assert abs(heading_error) < 1e-9
        if previous is not None:
            assert abs(state[UavState.HEADING] - previous[UavState.HEADING]) < 0.1  # unwrapped
            expected = (state[UavState.VX] - previous[UavState.VX]) / 0.025
            assert state[UavState.AX] == pytest.approx(expected, rel=1e-6, abs=1e-6)
        previous = state
    assert previous[UavState.HEADING] > math.pi  # went on past pi without a jump


def test_non_finite_messages_give_nothing():
    quad = UAVSimulator().quadrotor.state
    bad = _odometry(1.0, quad)
    bad.twist.twist.linear.x = math.nan
    odometry = OdometryState()
    assert odometry.update(bad) is None
    zero = _odometry(1.0, quad)
    zero.pose.pose.orientation = Msg(x=0.0, y=0.0, z=0.0, w=0.0)
    assert odometry.update(zero) is None
    q = quaternion_from_euler_zyx(0.0, 0.0, 1.0)
    pose = Msg(position=_vec((1.0, 2.0, 0.5)), orientation=_quaternion(q))
    msg = Msg(header=Msg(stamp=_stamp(2.5), frame_id="world"), pose=pose)
    measurement = deck_measurement(msg, 2.6)
    assert (measurement.t, measurement.t_received, measurement.heading) == (2.5, 2.6, 1.0)
    msg.pose.position.y = math.inf
    assert deck_measurement(msg, 2.6) is None


def test_the_library_does_not_import_rospy():
    code = (
        "import sys, curvitrack.ros.node, curvitrack.ros.sim_node, curvitrack.cli.sim_ros; "
        "assert 'rospy' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_sim_ros_without_a_master_is_a_one_line_error(capsys, monkeypatch):
    monkeypatch.setenv("ROS_MASTER_URI", f"http://127.0.0.1:{free_port()}/")
    assert main(["sim-ros", "--speed", "3"]) == 2
    err = capsys.readouterr().err
    assert ("no ROS master at" in err or "is not importable" in err) and err.count("\n") == 1
    assert main(["sim-ros", "--speed", "30"]) == 2  # the chase is checked first
    assert "more than vessel 'fast' can hold" in capsys.readouterr().err


def test_sim_ros_takes_a_rung_of_the_ladder(capsys, monkeypatch):
    monkeypatch.setenv("ROS_MASTER_URI", f"http://127.0.0.1:{free_port()}/")
    assert main(["sim-ros", "--conditions", "nope"]) == 2
    assert "unknown conditions 'nope'" in capsys.readouterr().err
    # a known rung builds and checks its chase before ROS is needed
    assert main(["sim-ros", "--conditions", "vrx", "--speed", "3"]) == 2
    err = capsys.readouterr().err
    assert "no ROS master at" in err or "is not importable" in err
