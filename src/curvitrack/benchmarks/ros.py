"""``curvitrack bench ros``: the ``curvitrack-ros`` node on the wall clock against a roscore of
its own (docs/ros.md).

The study's chase (recorded offline: :func:`~curvitrack.ros.recording.record_chase`, the UAV
following) is replayed in real time into the node: each marker pose at its recorded arrival
(30 Hz, after the camera's latency; stamped with its exposure time) and the UAV's odometry at the
control ticks (20 Hz). The node ticks at ``--rate`` (one tick per period: at the first pose of
the period, or with ``--grid`` on the multiples of the period) and its full Autopilot runs (USV
and heave predictors, mission, MPC). Measured after ``--warmup``:

- ``cmd_rate_hz``: commands received per second of their stamps (goal: the rate +-5 %);
- ``latency_median_ms`` / ``latency_p99_ms``: wall time in the node from a pose message's arrival
  (its callback) to the publication of the command whose tick used it (goal: <= 5 / 20 ms); it
  includes the wait for the tick (none for the first pose of a period; with ``--grid`` up to one
  period, 20 ms at 50 Hz);
- ``tick_median_ms`` / ``tick_p99_ms``: wall time of one tick (Autopilot and publication).
"""

from __future__ import annotations

import json
import sys
import tempfile
import threading
import time
from pathlib import Path

import click
import numpy as np


def run(rate: float, duration: float, warmup: float, grid: bool = False) -> dict[str, float]:
    """Start roscore and the node, replay ``warmup + duration`` seconds, measure (docstring)."""
    from curvitrack.ros.master import RosCore, require_master, stop_process
    from curvitrack.ros.recording import record_chase

    ticks = record_chase(warmup + duration, None, 0)
    with tempfile.TemporaryDirectory(prefix="bench-ros-") as folder, RosCore(Path(folder)) as core:
        require_master()
        script = Path(sys.executable).parent / "curvitrack-ros"
        argv = [str(script), "_chase_config:=''", f"_rate:={rate}", "_path_rate:=10"]
        argv.append(f"_tick_on_pose:={'false' if grid else 'true'}")
        node = core.start(argv, "curvitrack")
        try:
            return _measure(ticks, warmup, duration, core, node) | {"tick_on_pose": not grid}
        finally:
            stop_process(node)


def _measure(ticks, warmup: float, duration: float, core, node) -> dict[str, float]:
    import rospy
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from nav_msgs.msg import Odometry
    from std_srvs.srv import Trigger

    from curvitrack.errors import InputError
    from curvitrack.ros.convert import fill_odometry, fill_pose

    rospy.init_node("curvitrack_bench", disable_signals=True)
    deck = rospy.Publisher("/curvitrack/deck_pose", PoseStamped, queue_size=100)
    odom = rospy.Publisher("/curvitrack/uav_odom", Odometry, queue_size=100)
    stamps: list[float] = []
    lock = threading.Lock()

    def on_cmd(msg) -> None:
        with lock:
            stamps.append(msg.header.stamp.to_sec())

    rospy.Subscriber("/curvitrack/cmd_vel", TwistStamped, on_cmd, queue_size=100)
    try:
        rospy.wait_for_service("/curvitrack/timing", timeout=60.0)
    except rospy.ROSException:
        raise InputError(f"the node did not start: {core.log('curvitrack')}") from None
    timing = rospy.ServiceProxy("/curvitrack/timing", Trigger)
    deadline = time.monotonic() + 30.0
    while not (deck.get_num_connections() and odom.get_num_connections()):
        if time.monotonic() > deadline or node.poll() is not None:
            raise InputError(f"the node did not subscribe: {core.log('curvitrack')}")
        time.sleep(0.05)
    events = [(tick.t, 1, tick) for tick in ticks]  # odometry at the tick, after its poses
    events += [(pose.t_received, 0, pose) for tick in ticks for pose in tick.poses]
    events.sort(key=lambda event: event[:2])
    start = rospy.Time.now().to_sec()
    measured_from = None
    for t, kind, item in events:
        wait = start + t - rospy.Time.now().to_sec()
        if wait > 0:
            time.sleep(wait)
        if kind == 0:
            deck.publish(
                fill_pose(PoseStamped(), rospy.Time.from_sec(start + item.t), "world", item)
            )
            continue
        odom.publish(fill_odometry(Odometry(), rospy.Time.from_sec(start + t), "world", item))
        if measured_from is None and t >= warmup:
            measured_from = json.loads(timing().message)
            with lock:
                first_cmd = len(stamps)
    if measured_from is None:
        raise InputError(f"nothing measured: the replay ends before its warm-up of {warmup:g} s")
    time.sleep(0.1)
    samples = json.loads(timing().message)
    with lock:
        window = np.asarray(stamps[first_cmd:])
    latency = np.asarray(samples["latency_s"][len(measured_from["latency_s"]) :]) * 1e3
    tick_ms = np.asarray(samples["tick_s"][len(measured_from["tick_s"]) :]) * 1e3
    rospy.signal_shutdown("bench done")
    return {
        "cmd_rate_hz": float((len(window) - 1) / (window[-1] - window[0])),
        "latency_median_ms": float(np.median(latency)),
        "latency_p99_ms": float(np.percentile(latency, 99)),
        "tick_median_ms": float(np.median(tick_ms)),
        "tick_p99_ms": float(np.percentile(tick_ms, 99)),
        "poses": int(latency.size),
        "commands": int(window.size),
        "duration_s": duration,
    }


@click.command("ros")
@click.option("--rate", type=float, default=50.0, show_default=True, help="Node ~rate [Hz].")
@click.option("--duration", type=float, default=20.0, show_default=True, help="Measured [s].")
@click.option("--warmup", type=float, default=5.0, show_default=True, help="Unmeasured [s].")
@click.option("--grid", is_flag=True, help="Tick on the fixed grid (~tick_on_pose false).")
@click.option("--json", "as_json", is_flag=True, help="Print the numbers as JSON.")
def ros(rate: float, duration: float, warmup: float, grid: bool, as_json: bool) -> None:
    """The curvitrack-ros node on the wall clock: command rate and pose-to-command latency
    (needs ROS 1: docs/ros.md). A benchmark, not a test: quote the load beside it."""
    from curvitrack.configbase import require_finite

    require_finite("--rate", rate, positive=True)
    require_finite("--duration", duration, positive=True)
    require_finite("--warmup", warmup, non_negative=True)
    result = run(rate, duration, warmup, grid)
    if as_json:
        click.echo(json.dumps(result))
        return
    click.echo(
        f"cmd_vel {result['cmd_rate_hz']:.2f} Hz (goal {rate:g} +-5 %); pose-to-command latency "
        f"median {result['latency_median_ms']:.2f} ms, p99 {result['latency_p99_ms']:.2f} ms "
        f"(goal <= 5 / 20 ms); tick median {result['tick_median_ms']:.2f} ms, p99 "
        f"{result['tick_p99_ms']:.2f} ms; {result['poses']} poses, {result['commands']} commands"
    )
