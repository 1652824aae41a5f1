"""The node's full-state reference (``~reference``) and its vehicle-response parameters.

Without ROS: the reference's points against a plan's exact state in time
(:meth:`curvitrack.control.plan.Plan.state_at`). Against a real roscore (skipped without ROS:
tests/ros_harness.py): the node's ``~reference`` and ``~cmd_vel`` equal the offline Autopilot's
built with the same parameters, which ``~stats`` reports; a bad parameter stops the node with
one line.
"""

from __future__ import annotations

import os
import subprocess
import threading
import time
from types import SimpleNamespace as Msg

import numpy as np
import pytest
from tests.ros_harness import BIN, NodeClient, ros_session_fixture, stop
from tests.test_ros_node import PERIOD_NS, RATE, T0_NS, ReferenceReplay, Replay

from curvitrack.control.autopilot import Autopilot
from curvitrack.control.plan import Plan
from curvitrack.control.uav_model import (
    ACCELERATION,
    N_INPUTS,
    N_STATES,
    POSITION,
    VELOCITY,
    TripleIntegratorModel,
    UavState,
)
from curvitrack.geometry import quaternion_from_euler_zyx
from curvitrack.ros.convert import TrajectoryTypes, fill_reference, reference_points
from curvitrack.ros.node import LAUNCH_FOLDER, autopilot_config, with_parameters
from curvitrack.ros.recording import Tick, record_chase

DT_P = 0.01
#: the vehicle's response, unlike the study's defaults (0.37 s, 0.29 s, no delay); a delay of
#: 3.5 plan steps puts the reference between two planned states; the vertical axis answers
#: sooner (its own delay: the reference's z from another time of the plan)
RESPONSE = {
    "horizontal_response_time": 0.25,
    "vertical_response_time": 0.15,
    "command_delay": 0.035,
    "vertical_command_delay": 0.02,
    "tracking_start": "plan",
}
STRIDE = 7


def _plan(steps: int, control: int, seed: int) -> Plan:
    """A plan of random jerks (the last one held) rolled out exactly from a random state."""
    rng = np.random.default_rng(seed)
    model = TripleIntegratorModel(DT_P)
    start = rng.normal(size=N_STATES)
    inputs = rng.normal(scale=20.0, size=(control, N_INPUTS))
    states, state = np.empty((steps, N_STATES)), start
    for m in range(steps):
        state = model.D @ state + model.E @ inputs[min(m, control - 1)]
        states[m] = state
    return Plan(3.0, start, inputs, states, DT_P)


def _command(plan: Plan, delay: float) -> Msg:
    """What reference_points reads of a Command whose plan is ``plan``."""
    return Msg(t=plan.t0, reference=plan.sample(plan.t0 + delay), planned_states=plan.states)


@pytest.mark.parametrize(
    ("delay", "steps", "stride"),
    [
        (0.0, 100, 10),  # the sample is the plan's start
        (0.03, 100, 10),  # on a planned state
        (0.0347, 100, 7),  # between two
        (0.1, 100, 10),  # on the first kept state: one point for the instant
        (0.25, 20, 3),  # past the plan's end (the last jerk held on)
    ],
)
def test_reference_points_are_the_plans_states_at_their_times(delay, steps, stride):
    plan = _plan(steps, min(steps, 8), seed=round(delay * 1e4))
    offsets, points = reference_points(_command(plan, delay), DT_P, stride)
    assert offsets[0] == round(delay * 1e9)
    assert np.all(np.diff(offsets) > 0)
    # the sample's state in full, its heading acceleration included (PlanSample has none)
    np.testing.assert_allclose(points[0], plan.state_at(plan.t0 + delay), rtol=0, atol=1e-9)
    kept = [m for m in range(stride, steps + 1, stride) if round(m * DT_P * 1e9) > offsets[0]]
    assert offsets[1:].tolist() == [round(m * DT_P * 1e9) for m in kept]
    np.testing.assert_array_equal(points[1:], plan.states[np.array(kept, dtype=int) - 1])


def test_no_reference_without_a_finite_plan():
    plan = _plan(100, 40, seed=1)
    assert reference_points(Msg(t=3.0, reference=None, planned_states=None), DT_P, 10) is None
    broken = plan.states.copy()
    broken[50, UavState.VZ] = np.nan
    command = Msg(t=3.0, reference=plan.sample(3.0), planned_states=broken)
    assert reference_points(command, DT_P, 10) is None


def _types() -> TrajectoryTypes:
    def vector():
        return Msg(x=None, y=None, z=None)

    return TrajectoryTypes(
        point=lambda: Msg(transforms=None, velocities=None, accelerations=None),
        transform=lambda: Msg(translation=vector(), rotation=Msg(x=0, y=0, z=0, w=0)),
        twist=lambda: Msg(linear=vector(), angular=vector()),
        duration=lambda ns: ns,
    )


def _rows(msg) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times [ns], states (n, 12) but the heading, quaternions (n, 4)) of a trajectory."""
    times, states, quaternions = [], [], []
    for point in msg.points:
        (transform,), (velocity,), (acceleration,) = (
            point.transforms, point.velocities, point.accelerations
        )  # fmt: skip
        state = np.zeros(N_STATES)
        for block, v in (
            (POSITION, transform.translation),
            (VELOCITY, velocity.linear),
            (ACCELERATION, acceleration.linear),
        ):
            state[block[:3]] = (v.x, v.y, v.z)
        state[UavState.HEADING_RATE] = velocity.angular.z
        state[UavState.HEADING_ACC] = acceleration.angular.z
        assert (velocity.angular.x, velocity.angular.y) == (0.0, 0.0)
        assert (acceleration.angular.x, acceleration.angular.y) == (0.0, 0.0)
        duration = point.time_from_start
        times.append(duration if isinstance(duration, int) else duration.to_nsec())
        states.append(state)
        r = transform.rotation
        quaternions.append((r.x, r.y, r.z, r.w))
    return np.array(times), np.array(states), np.array(quaternions)


def _check_trajectory(msg, offsets, points, stamp, frame="world", joint="base_link"):
    assert (msg.header.stamp, msg.header.frame_id, msg.joint_names) == (stamp, frame, [joint])
    times, states, quaternions = _rows(msg)
    assert times.tolist() == offsets.tolist()
    without_heading = np.delete(points, UavState.HEADING, axis=1)
    np.testing.assert_allclose(np.delete(states, UavState.HEADING, axis=1), without_heading,
                               rtol=0, atol=1e-9)  # fmt: skip
    headings = [quaternion_from_euler_zyx(0.0, 0.0, h) for h in points[:, UavState.HEADING]]
    np.testing.assert_allclose(quaternions, headings, rtol=0, atol=1e-9)


def test_fill_reference_puts_each_state_in_its_fields():
    plan = _plan(100, 40, seed=2)
    offsets, points = reference_points(_command(plan, 0.02), DT_P, 10)
    msg = fill_reference(Msg(header=Msg()), "stamp", "world", "base_link", offsets, points,
                         _types())  # fmt: skip
    assert len(msg.points) == 11  # 0.02 s, then 0.1 .. 1.0 s
    _check_trajectory(msg, offsets, points, "stamp")


# ----------------------------------------------------------------- against a real roscore
@pytest.fixture(scope="module")
def ros(tmp_path_factory):
    yield from ros_session_fixture(tmp_path_factory)


@pytest.fixture(scope="module")
def following() -> list[Tick]:
    """2.5 s of the study's chase, the UAV following."""
    return record_chase(2.5, None, 3)


class ReferenceClient(NodeClient):
    """A :class:`NodeClient` that also collects ``~reference`` by header stamp [ns]."""

    def __init__(self, session, name: str) -> None:
        from trajectory_msgs.msg import MultiDOFJointTrajectory

        super().__init__(session, name)
        self.references: dict[int, MultiDOFJointTrajectory] = {}
        self._arrived = threading.Condition()
        self._reference_sub = self.rospy.Subscriber(
            f"/{name}/reference", MultiDOFJointTrajectory, self._on_reference, queue_size=1000
        )
        deadline = time.monotonic() + 30.0
        while not self._reference_sub.get_num_connections():
            assert time.monotonic() < deadline, "the node did not publish ~reference"
            time.sleep(0.02)

    def _on_reference(self, msg) -> None:
        with self._arrived:
            self.references[msg.header.stamp.to_nsec()] = msg
            self._arrived.notify_all()

    def wait_for_references(self, stamps: set[int], timeout: float = 30.0) -> None:
        with self._arrived:
            ok = self._arrived.wait_for(lambda: stamps <= set(self.references), timeout)
        assert ok, f"missing references: {sorted(stamps - set(self.references))[:3]}"

    def close(self) -> None:
        self._reference_sub.unregister()
        super().close()


def test_reference_and_commands_follow_the_response_parameters(ros, following):
    """On the fixed grid, the UAV following: the node's commands and references equal those of
    an offline Autopilot whose config has the parameters' response times, delay and start."""
    config = with_parameters(autopilot_config("", ""), {f"~{k}": v for k, v in RESPONSE.items()})
    assert config.vehicle != autopilot_config("", "").vehicle  # the parameters change it
    params = {"rate": RATE, "chase_config": "''", "tick_on_pose": False}
    process = ros.autopilot("ref_follow", **params, **RESPONSE, reference_stride=STRIDE)
    try:
        client = ReferenceClient(ros, "ref_follow")
        assert client.stats()["tracking"] == {
            "start": "plan",
            "horizontal_response_time": 0.25,
            "vertical_response_time": 0.15,
            "command_delay": 0.035,
            "vertical_command_delay": 0.02,
        }
        run = ReferenceReplay(ros, client, Replay(tick_on_pose=False))
        run.reference = Autopilot(config)
        run.set_clock(T0_NS - PERIOD_NS)
        for k, tick in enumerate(following):
            tick_ns = T0_NS + k * PERIOD_NS
            run.odom(tick, tick_ns)
            for m in tick.poses:
                run.pose(m)
            run.advance_to(tick_ns)
        planned = {ns: c for ns, _, c in run.results if c is not None and c.reference is not None}
        assert len(planned) == len(following)  # every tick with odometry has a plan
        client.wait_for_references(set(planned))
        assert set(client.references) == set(planned)  # none while braking or without a command
        for ns, got, expected in run.results:
            if expected is None:
                continue
            twist = got.twist
            np.testing.assert_allclose(
                [twist.linear.x, twist.linear.y, twist.linear.z, twist.angular.z],
                [*expected.velocity, expected.heading_rate], rtol=0, atol=1e-9,
            )  # fmt: skip
            msg = client.references[ns]
            offsets, points = reference_points(expected, config.mpc.dt_p, STRIDE)
            _check_trajectory(msg, offsets, points, got.header.stamp)
            assert offsets[0] == 35_000_000  # the first point: the plan at the command delay
            np.testing.assert_allclose(points[0, POSITION[:3]], expected.reference.position,
                                       rtol=0, atol=1e-12)  # fmt: skip
            assert len(msg.points) == 1 + len(range(STRIDE, 101, STRIDE))
        client.close()
    finally:
        stop(process)
        print(ros.log("ref_follow")[-2000:])


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"command_delay": 2.0}, "parameter ~command_delay: Input should be less than or equal "
         "to 1 (got 2.0)"),
        ({"horizontal_response_time": -0.1}, "parameter ~horizontal_response_time: Input should "
         "be greater than or equal to 0 (got -0.1)"),
        ({"vertical_response_time": "slow"}, "parameter ~vertical_response_time: Input should be "
         "a valid number, unable to parse string as a number (got 'slow')"),
        ({"tracking_start": "maybe"}, "parameter ~tracking_start: Input should be 'plan' or "
         "'measured' (got 'maybe')"),
        ({"reference_stride": 0}, "parameter ~reference_stride must be a whole number >= 1, "
         "got 0"),
    ],
)  # fmt: skip
def test_a_bad_response_parameter_stops_the_node_with_one_line(ros, params, message):
    name = f"ref_bad_{next(iter(params))}"  # its own name: parameters stay on the server
    process = ros.autopilot(name, chase_config="''", **params)
    try:
        assert process.wait(timeout=120) == 2
    finally:
        stop(process)
    errors = [line for line in ros.log(name).splitlines() if line.startswith("error:")]
    assert errors == [f"error: {message}"], ros.log(name)


def test_autopilot_launch_passes_only_the_response_parameters_given(ros):
    env = ros.env | {"PATH": f"{BIN}:{os.environ['PATH']}", "ROS_PACKAGE_PATH": str(LAUNCH_FOLDER)}
    argv = ["roslaunch", "--dump-params", "curvitrack", "autopilot.launch", "config:=x.toml"]

    def dumped(*args: str) -> str:
        run = subprocess.run([*argv, *args], env=env, capture_output=True, text=True,
                             timeout=120, check=True)  # fmt: skip
        return run.stdout

    given = dumped("command_delay:=0.03", "tracking_start:=measured")
    assert "/curvitrack/command_delay: 0.03" in given
    assert "/curvitrack/tracking_start: measured" in given
    assert "response_time" not in given  # not given: the config's own values
    assert "command_delay" not in dumped() and "tracking_start" not in dumped()
