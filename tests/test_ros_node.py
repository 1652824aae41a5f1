"""The curvitrack-ros node against a real roscore (skipped without ROS: tests/ros_harness.py).

A simulated chase is replayed through the node's topics on a deterministic /clock; every
command must equal the offline Autopilot's on the same inputs to 1e-9.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass

import numpy as np
import pytest
from tests.ros_harness import BIN, NodeClient, ros_session_fixture, stop

from curvitrack.control.autopilot import Autopilot
from curvitrack.prediction.measurements import PoseMeasurement
from curvitrack.ros.convert import OdometryState, deck_measurement, fill_odometry, fill_pose
from curvitrack.ros.node import LAUNCH_FOLDER as LAUNCH
from curvitrack.ros.node import autopilot_config
from curvitrack.ros.recording import Tick, record_chase
from curvitrack.ros.tick_slots import TickSlots

T0_NS = 10_000_000_000  # the replay's clock starts at 10 s (0 is "no clock" to ROS)
RATE = 20.0  # the chase's control rate
PERIOD_NS = 50_000_000


@pytest.fixture(scope="module")
def ros(tmp_path_factory):
    yield from ros_session_fixture(tmp_path_factory)


@pytest.fixture(scope="module")
def recorded_chase() -> list[Tick]:
    """A chase of the study's vehicle (landing at 2.5 s), flown by the offline Autopilot."""
    return record_chase(6.0, 2.5, 3)


def _stamp(rospy, seconds: float):
    return rospy.Time(nsecs=round(seconds * 1e9))


def _pose_msg(rospy, m: PoseMeasurement, frame: str = "world"):
    from geometry_msgs.msg import PoseStamped

    return fill_pose(PoseStamped(), _stamp(rospy, T0_NS / 1e9 + m.t), frame, m)


def _odom_msg(rospy, tick: Tick, ns: int):
    from nav_msgs.msg import Odometry

    return fill_odometry(Odometry(), rospy.Time(nsecs=ns), "world", tick)


@dataclass
class Replay:
    """What to do during a replay (tick indices)."""

    land_at: int = 50
    abort_at: int | None = None
    gap: tuple[float, float] | None = None  # marker poses stamped in [a, b) s are withheld
    garbage_at: tuple[int, ...] = ()  # a NaN pose and a pose in frame "map" at these ticks
    odom_until: int | None = None  # no odometry after this tick
    #: False: a recorded tick's messages arrive on the previous tick's clock (the fixed grid's
    #: ticks); True: each marker pose at its recorded arrival (the clock is set there), the
    #: odometry at its tick's time, so that the node ticks at a pose's arrival
    arrivals: bool = False
    tick_on_pose: bool = True
    rate: float = RATE  # the node's ~rate [Hz]


class ReferenceReplay:
    """The test's side of a replay: drives the node's clock and inputs, and mirrors them into the
    offline Autopilot with the node's tick rule (:class:`TickSlots`, the same code)."""

    def __init__(self, ros, client: NodeClient, plan: Replay) -> None:
        self.rospy, self.client = ros.rospy, client
        self.reference = Autopilot(autopilot_config("", ""))
        self.slots = TickSlots(round(1e9 / plan.rate), plan.tick_on_pose)
        self.odometry = OdometryState()
        self.clock_ns, self.sent, self.on_arrival = 0, 0, 0
        self.state, self.odom_arrival_ns = None, None
        self.pending: list[PoseMeasurement] = []
        #: (tick time [ns], the node's command, the reference's command or None: zero velocity)
        self.results: list = []

    def set_clock(self, ns: int) -> None:
        self.client.set_clock(ns)
        self.clock_ns = ns
        if not self.slots.started:
            self.slots.start(ns)
        if self.slots.due(ns, bool(self.pending)):
            self._tick()

    def advance_to(self, ns: int) -> None:
        """Set the clock to every end of a period before ``ns``, then to ``ns``."""
        period = self.slots.period_ns
        for grid in range((self.clock_ns // period + 1) * period, ns, period):
            self.set_clock(grid)
        if ns > self.clock_ns:
            self.set_clock(ns)

    def _tick(self) -> None:
        ns = self.clock_ns
        self.slots.ticked(ns)
        got = self.client.command_at(ns)
        fresh = self.odom_arrival_ns is not None and ns - self.odom_arrival_ns <= 200_000_000
        expected = None  # more than the node's odometry timeout: zero velocity, poses kept
        if fresh:
            expected = self.reference.tick(ns / 1e9, self.state, self.pending)
            self.pending = []
        self.results.append((ns, got, expected))

    def _delivered(self) -> None:
        self.client.wait_for(
            lambda stats, n=self.sent: (
                sum(stats["received"].values()) + sum(stats["dropped"].values()) == n
            ),
            f"{self.sent} messages",
        )

    def odom(self, tick: Tick, stamp_ns: int) -> None:
        msg = _odom_msg(self.rospy, tick, stamp_ns)
        self.client.odom.publish(msg)
        self.sent += 1
        self._delivered()
        self.state, self.odom_arrival_ns = self.odometry.update(msg), self.clock_ns

    def pose(self, m: PoseMeasurement) -> None:
        """A marker pose: the first of its period ticks the node in the pose's callback."""
        msg = _pose_msg(self.rospy, m)
        self.client.deck.publish(msg)
        self.sent += 1
        self._delivered()
        self.pending.append(deck_measurement(msg, self.clock_ns / 1e9))
        if self.slots.due(self.clock_ns, True):
            self.on_arrival += 1
            self._tick()

    def garbage(self, msgs) -> None:
        for msg in msgs:  # dropped and counted by the node: no tick
            self.client.deck.publish(msg)
            self.sent += 1
        self._delivered()

    def call(self, service: str) -> None:
        self.client.call(service)
        getattr(self.reference, "request_landing" if service == "land" else "abort")()


def replay(ros, ticks: list[Tick], plan: Replay, name: str):
    """Replay ``ticks`` into a fresh node; return (ticks from T0 on as (time [ns], node command,
    reference command), stats, modes, ticks at a pose's arrival)."""
    rospy = ros.rospy
    params = {"rate": plan.rate, "chase_config": "''", "tick_on_pose": plan.tick_on_pose}
    process = ros.autopilot(name, **params)
    try:
        client = NodeClient(ros, name)
        run = ReferenceReplay(ros, client, plan)
        run.set_clock(T0_NS - PERIOD_NS)
        for k, tick in enumerate(ticks):
            tick_ns = T0_NS + k * PERIOD_NS
            if k == plan.land_at:
                run.call("land")
            if k == plan.abort_at:
                run.call("abort")
            if not plan.arrivals and (plan.odom_until is None or k <= plan.odom_until):
                run.odom(tick, tick_ns)
            for m in tick.poses:
                if plan.arrivals:
                    run.advance_to(min(T0_NS + round(m.t_received * 1e9), tick_ns))
                if not (plan.gap and plan.gap[0] <= m.t < plan.gap[1]):
                    run.pose(m)
            if k in plan.garbage_at:
                nan = PoseMeasurement(tick.t, math.nan, 0.0, 0.0, 0.0)
                wrong_frame = _pose_msg(rospy, tick.poses[0] if tick.poses else nan, "map")
                run.garbage([_pose_msg(rospy, nan), wrong_frame])
            run.advance_to(tick_ns)
            if plan.arrivals and (plan.odom_until is None or k <= plan.odom_until):
                run.odom(tick, tick_ns)
        stats, modes = client.stats(), list(client.modes)
        client.close()
        return [r for r in run.results if r[0] >= T0_NS], stats, modes, run.on_arrival
    finally:
        stop(process)
        print(ros.log(name)[-2000:])


def _vector(msg) -> np.ndarray:
    v, w = msg.twist.linear, msg.twist.angular
    return np.array([v.x, v.y, v.z, w.x, w.y, w.z])


def test_replay_equals_the_offline_autopilot_and_safety_rules(ros, recorded_chase):
    """Landing at tick 50 (2.5 s), the marker withheld over [4.0, 4.8) s, garbage at three
    ticks, odometry lost after tick 105 (5.25 s)."""
    plan = Replay(gap=(4.0, 4.8), garbage_at=(10, 60, 90), odom_until=105)
    results, stats, modes, _ = replay(ros, recorded_chase, plan, "ap_replay")
    compared = 0
    for tick_ns, got, expected in results:
        assert got.header.stamp.to_nsec() == tick_ns and got.header.frame_id == "world"
        assert np.all(np.isfinite(_vector(got)))
        if expected is None:  # more than 0.2 s without odometry: zero velocity
            assert np.all(_vector(got) == 0.0)
            continue
        vector = np.array([*expected.velocity, 0.0, 0.0, expected.heading_rate])
        np.testing.assert_allclose(_vector(got), vector, rtol=0, atol=1e-9)
        compared += 1
    assert compared == plan.odom_until + 1 + 3  # odometry 0.05-0.2 s old is still used
    assert len(results) > compared
    assert any(m.startswith("no odometry for") for m in modes[-3:]), modes[-3:]
    assert stats["dropped"] == {"deck_pose non-finite": 3, "deck_pose frame 'map'": 3}
    # the lost marker: landing before the gap, abort 0.5 s after the last pose before it
    references = {tick_ns: expected for tick_ns, _, expected in results if expected is not None}
    mode_at = {(ns - T0_NS) / 1e9: c.mode.value for ns, c in references.items()}
    assert mode_at[3.95] == "landing"
    last_seen = max(m.t for tick in recorded_chase for m in tick.poses if m.t < 4.0)
    aborted = min(t for t, mode in mode_at.items() if t > 4.0 and mode == "abort")
    assert 0.5 < aborted - last_seen <= 0.5 + 2 / RATE
    assert "abort" in modes


def test_land_and_abort_services(ros, recorded_chase):
    plan = Replay(land_at=20, abort_at=60, tick_on_pose=False)  # the fixed grid
    results, stats, modes, _ = replay(ros, recorded_chase[:70], plan, "ap_services")
    for _, got, expected in results:
        vector = np.array([*expected.velocity, 0.0, 0.0, expected.heading_rate])
        np.testing.assert_allclose(_vector(got), vector, rtol=0, atol=1e-9)
    commands = [expected for _, _, expected in results]
    assert commands[59].mode.value == "landing" and commands[60].mode.value != "landing"
    assert [e.detail for e in commands[60].events if e.kind == "abort"] == ["abort requested"]
    assert sum("abort: abort requested" in mode for mode in modes) == 1, modes[55:65]
    assert stats["dropped"] == {} and stats["ticks"] >= 70


def test_ticks_at_pose_arrivals_equal_the_offline_autopilot(ros, recorded_chase):
    """At 50 Hz, each marker pose arriving at its recorded time and the clock visiting every
    period's end: the node ticks at the first pose of a period (in its callback), else at the
    period's end (or its opening for a pose left waiting); the offline Autopilot on the same
    tick rule gives the same commands, exactly one per period."""
    ticks = recorded_chase[:60]
    plan = Replay(land_at=30, arrivals=True, rate=50.0)
    results, stats, modes, on_arrival = replay(ros, ticks, plan, "ap_on_pose")
    for _, got, expected in results:
        if expected is None:  # a pose before the first odometry: zero velocity
            assert np.all(_vector(got) == 0.0)
            continue
        vector = np.array([*expected.velocity, 0.0, 0.0, expected.heading_rate])
        np.testing.assert_allclose(_vector(got), vector, rtol=0, atol=1e-9)
    assert sum(expected is None for _, _, expected in results) <= 2
    stamps = np.array([ns for ns, _, _ in results])
    period = 20_000_000
    slots = -(-stamps // period) - 1
    assert np.array_equal(slots, np.arange(slots[0], slots[0] + len(slots)))  # one per period
    arrivals = [T0_NS + round(m.t_received * 1e9) for t in ticks for m in t.poses]
    # a pose at a period's end arrives after that end's tick: it waits for the next period
    eligible = {-(-a // period) - 1 for a in arrivals if a % period and a > T0_NS}
    assert on_arrival >= 0.9 * len(eligible) > 0, (on_arrival, len(eligible), len(arrivals))
    assert stats["dropped"] == {} and any(m.startswith("landing") for m in modes)


def test_closed_loop_over_ros_lands_in_calm_water_at_3_m_s(ros):
    """roslaunch chase.launch: sim-ros + curvitrack-ros in lock-step on the simulated clock, the
    study's mission (triangle, `fast` WAM-V at 3 m/s, the UAV following), calm water. Run twice:
    lock-step makes the run the same whatever the machine's load (before the simulator waited
    for the autopilot to receive each step's messages, the offsets of three runs were 0.01,
    0.25 and 0.33 m, and on a loaded machine the landing never started)."""
    env = {"PATH": f"{BIN}:{os.environ['PATH']}", "ROS_PACKAGE_PATH": str(LAUNCH)}
    argv = ["roslaunch", "curvitrack", "chase.launch", "sea_state:=calm", "speed:=3"]
    argv += ["landing_time:=3", "real_time_factor:=0"]
    summaries = []
    for run in range(2):
        launch = ros.start(argv, f"roslaunch{run}", env)
        try:
            assert launch.wait(timeout=900) == 0, ros.log(f"roslaunch{run}")
        finally:
            stop(launch)
        log = ros.log(f"roslaunch{run}").splitlines()
        summary = json.loads([line for line in log if line.startswith('{"outcome')][-1])
        assert summary["outcome"] == "success", (summary, log)
        assert summary["offset_m"] < 0.5 and summary["commands"] > 100
        assert summary["simulated_s"] < 3 + 30  # within the study's landing budget
        summary.pop("wall_time_s")
        summary.pop("commands")  # also counts the commands before the start, while nodes connect
        summaries.append(summary)
    assert summaries[0] == summaries[1]


def test_autopilot_launch_resolves_the_node_and_its_remaps(ros):
    import subprocess

    env = ros.env | {"PATH": f"{BIN}:{os.environ['PATH']}", "ROS_PACKAGE_PATH": str(LAUNCH)}
    argv = ["roslaunch", "--args", "/curvitrack", "curvitrack", "autopilot.launch"]
    argv += ["config:=x.toml", "cmd_vel:=/uav1/mavros/setpoint_velocity/cmd_vel"]
    out = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=120, check=True)
    assert str(LAUNCH / "bin" / "autopilot") in out.stdout
    assert "~cmd_vel:=/uav1/mavros/setpoint_velocity/cmd_vel" in out.stdout


def test_a_clock_that_jumps_back_restarts_the_autopilot(ros, recorded_chase):
    """A looped bag: the node starts a new flight instead of refusing every later tick."""
    process = ros.autopilot("ap_loop", rate=RATE, chase_config="''")
    try:
        client = NodeClient(ros, "ap_loop")
        rospy = ros.rospy
        for start_ns in (T0_NS, T0_NS - 2_000_000_000):  # the second run starts 2 s earlier
            client.set_clock(start_ns - PERIOD_NS)
            for k, tick in enumerate(recorded_chase[:10]):
                tick_ns = start_ns + k * PERIOD_NS
                client.odom.publish(_odom_msg(rospy, tick, tick_ns))
                client.set_clock(tick_ns)
                got = client.command_at(tick_ns)
            assert np.any(_vector(got) != 0.0)  # flying again: fresh odometry, a real command
        stats = client.stats()
        assert stats["dropped"] == {"clock jumped back": 1} and "tick refused" not in stats
        client.close()
    finally:
        stop(process)


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"tick_on_pose": "maybe"}, "parameter ~tick_on_pose must be true or false, got 'maybe'"),
        ({"rate": 0}, "parameter ~rate must be a finite number > 0, got 0.0"),
    ],
)
def test_bad_parameters_stop_the_node_with_one_line(ros, params, message):
    name = f"ap_bad_{next(iter(params))}"  # its own name: parameters stay on the server
    process = ros.autopilot(name, chase_config="''", **params)
    try:
        assert process.wait(timeout=120) == 2
    finally:
        stop(process)
    errors = [line for line in ros.log(name).splitlines() if line.startswith("error:")]
    assert errors == [f"error: {message}"], ros.log(name)
