"""``curvitrack-ros``: the :class:`~curvitrack.control.autopilot.Autopilot` as a ROS 1 node
(node name ``curvitrack``; docs/ros.md has the interface, the set-up and the launch files).

A thin wrapper: the callbacks turn messages into the Autopilot's types and queue them in arrival
order; the Autopilot ticks once per period of ``~rate`` on the ROS clock, at a marker pose's
arrival (in its callback) or at the period's end (:mod:`curvitrack.ros.tick_slots`, the rule in
whole nanoseconds: with ``/clock`` and ``use_sim_time`` a replay is deterministic) and the
command is published. Safety, in the node:

- no odometry for ``~odom_timeout`` (0.2 s): the command is zero velocity, ``~mode`` says why;
- a non-finite message, or a marker pose not in ``~frame_id``, is dropped and counted
  (``~stats``);
- with ``~camera_input`` image or pose, camera images (the built-in AprilTag detector) or a
  detector's camera-frame poses become world-frame marker poses through tf at their stamps
  (:mod:`curvitrack.ros.camera_input`); one without its transform, or that gives no pose, is
  dropped and counted (``~camera_drops``, ``~stats``);
- nothing non-finite is ever published (a non-finite command would be replaced by zero).

Besides the velocity command, every tick with a plan publishes the plan as a full-state
reference on ``~reference`` (:func:`~curvitrack.ros.convert.reference_points`), for vehicles
whose own tracker closes the position loop. The node parameters of :data:`CONFIG_PARAMETERS`
replace the config's vehicle response times, command delay and tracking start
(:func:`with_parameters`).

rospy is imported only here, when the node starts: the library works without ROS.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections import Counter, deque
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from curvitrack.control.autopilot import Autopilot, Command
from curvitrack.control.autopilot_config import AutopilotConfig
from curvitrack.errors import InputError
from curvitrack.geometry import quaternion_from_euler_zyx
from curvitrack.prediction.measurements import PoseMeasurement
from curvitrack.ros.camera_input import (
    DEFAULT_DROPS_RATE,
    DEFAULT_IMAGE_QUEUE,
    DEFAULT_TF_TIMEOUT,
    LOG_EVERY_S,
    CameraInput,
    CameraInputConfig,
    CameraInputMode,
    camera_input_config,
    camera_input_mode,
)
from curvitrack.ros.convert import (
    NSEC_PER_SEC,
    PATH_RATE_HZ,
    OdometryState,
    TrajectoryTypes,
    command_paths,
    deck_measurement,
    fill_pose,
    fill_reference,
    mode_text,
    reference_points,
    stamp_seconds,
)
from curvitrack.ros.tick_slots import TickSlots

NODE_NAME = "curvitrack"
#: the launch files, a ROS package named curvitrack for roslaunch (docs/ros.md)
LAUNCH_FOLDER = Path(__file__).parent / "launch"
#: node parameters and their defaults (docs/ros.md)
DEFAULT_RATE_HZ = 50.0
DEFAULT_FRAME = "world"
#: no odometry for this long [s]: zero velocity (docs/ros.md, "Safety")
DEFAULT_ODOM_TIMEOUT = 0.2
#: wall-time samples kept for ~timing
TIMING_SAMPLES = 100_000
DEFAULT_PATH_RATE_HZ = PATH_RATE_HZ
#: tick at a marker pose's arrival (one tick per period still); False: the fixed grid
DEFAULT_TICK_ON_POSE = True
#: ~reference keeps every this many plan steps (10 of the MPC's dt_p = 0.01 s: 0.1 s apart)
DEFAULT_REFERENCE_STRIDE = 10
#: ~reference's joint: the vehicle's body frame, by the ROS convention (REP 105)
DEFAULT_REFERENCE_JOINT = "base_link"
#: node parameters that replace a field of the Autopilot's config: name -> (table, field)
CONFIG_PARAMETERS: dict[str, tuple[str, str]] = {
    "~horizontal_response_time": ("vehicle", "horizontal_response_time"),
    "~vertical_response_time": ("vehicle", "vertical_response_time"),
    "~command_delay": ("vehicle", "command_delay"),
    "~vertical_command_delay": ("vehicle", "vertical_command_delay"),
    "~tracking_start": ("tracking", "start"),
}


def autopilot_config(config: str, chase_config: str | None) -> AutopilotConfig:
    """The Autopilot's config: ``~config``, a TOML file of :class:`AutopilotConfig`; or, for our
    simulator, ``~chase_config``: a TOML file of a chase study (empty string: its defaults),
    whose simulated vehicle gives the limits (the closed loop of ``study chase``)."""
    from curvitrack.configbase import load_config

    if chase_config is not None:
        from curvitrack.studies.chase_study import ChaseStudyConfig

        study = load_config(ChaseStudyConfig, chase_config) if chase_config else ChaseStudyConfig()
        return study.chase_config(landing_time=0.0).autopilot_config("curvitrack")
    if not config:
        raise InputError("parameter ~config: give a TOML file of AutopilotConfig (docs/ros.md)")
    return load_config(AutopilotConfig, config)


def camera_settings(camera_config: str, chase_config: str | None) -> CameraInputConfig:
    """The camera input's layout and detector: ``~camera_config``, a TOML file of
    :class:`~curvitrack.ros.camera_input.CameraInputConfig`; else, with ``~chase_config``, the
    chase's rendered camera (``chase.camera_chain``: the tags ``sim-ros --camera render``
    draws); else the defaults."""
    if camera_config or chase_config is None:
        return camera_input_config(camera_config)
    from curvitrack.configbase import load_config
    from curvitrack.studies.chase_study import ChaseStudyConfig

    study = load_config(ChaseStudyConfig, chase_config) if chase_config else ChaseStudyConfig()
    chain = study.chase.camera_chain
    return CameraInputConfig(layout=chain.layout, detector=chain.detector)


def with_parameters(config: AutopilotConfig, values: Mapping[str, Any]) -> AutopilotConfig:
    """``config`` with the node parameters ``values`` (names of :data:`CONFIG_PARAMETERS`)
    in place of its fields, validated as the config validates them (the same bounds).

    Raises:
        InputError: a value the field does not take, naming the parameter.
    """
    names = {place: name for name, place in CONFIG_PARAMETERS.items()}
    tables: dict[str, dict[str, Any]] = {}
    for name, value in values.items():
        table, field = CONFIG_PARAMETERS[name]
        tables.setdefault(table, {})[field] = value
    replaced = {}
    for table, fields in tables.items():
        current = getattr(config, table)
        try:
            replaced[table] = type(current).model_validate(current.model_dump() | fields)
        except ValidationError as error:
            problems = [
                f"parameter {names[(table, str(item['loc'][0]))]}: {item['msg']} "
                f"(got {item['input']!r})"
                for item in error.errors()
            ]
            raise InputError("; ".join(problems)) from None
    return config.model_copy(update=replaced)


class AutopilotNode:
    """The node (module docstring). Construct after ``rospy.init_node``; :meth:`spin` runs it.

    Args:
        config: the Autopilot's config.
        rate: tick rate [Hz]; frame_id: the world frame of every input and output;
        odom_timeout: [s]; path_rate: [Hz] of ``~predicted_path`` and ``~planned_path``;
        tick_on_pose: the tick rule (:class:`~curvitrack.ros.tick_slots.TickSlots`);
        reference_stride: ``~reference`` keeps every this many plan steps (a whole number
        >= 1); reference_joint: its joint name.
        camera_input: none, image or pose (:mod:`curvitrack.ros.camera_input`); camera_config:
        its layout and detector (None: the defaults); tf_timeout: wall time [s] a camera
        message waits for its transform; camera_drops_rate: [Hz] of ``~camera_drops`` (0: not
        published); image_queue: images kept while one is detected.
    """

    def __init__(
        self,
        config: AutopilotConfig,
        rate: float = DEFAULT_RATE_HZ,
        frame_id: str = DEFAULT_FRAME,
        odom_timeout: float = DEFAULT_ODOM_TIMEOUT,
        path_rate: float = DEFAULT_PATH_RATE_HZ,
        tick_on_pose: bool = DEFAULT_TICK_ON_POSE,
        reference_stride: int = DEFAULT_REFERENCE_STRIDE,
        reference_joint: str = DEFAULT_REFERENCE_JOINT,
        camera_input: CameraInputMode = "none",
        camera_config: CameraInputConfig | None = None,
        tf_timeout: float = DEFAULT_TF_TIMEOUT,
        camera_drops_rate: float = DEFAULT_DROPS_RATE,
        image_queue: int = DEFAULT_IMAGE_QUEUE,
    ) -> None:
        import rospy
        from geometry_msgs.msg import PoseStamped, Transform, Twist, TwistStamped
        from nav_msgs.msg import Odometry
        from nav_msgs.msg import Path as PathMsg
        from std_msgs.msg import String
        from std_srvs.srv import Trigger, TriggerResponse
        from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

        for name, value in (("~rate", rate), ("~odom_timeout", odom_timeout)):
            if not (math.isfinite(value) and value > 0.0):
                raise InputError(f"parameter {name} must be a finite number > 0, got {value}")
        whole = isinstance(reference_stride, int) and not isinstance(reference_stride, bool)
        if not (whole and reference_stride >= 1):
            raise InputError(
                f"parameter ~reference_stride must be a whole number >= 1, got {reference_stride!r}"
            )
        self.rospy, self._trigger_response = rospy, TriggerResponse
        self._msgs = {"twist": TwistStamped, "path": PathMsg, "pose": PoseStamped}
        self._trajectory = MultiDOFJointTrajectory
        self._trajectory_types = TrajectoryTypes(
            MultiDOFJointTrajectoryPoint, Transform, Twist, lambda ns: rospy.Duration(nsecs=ns)
        )
        self.reference_stride, self.reference_joint = reference_stride, reference_joint
        vehicle = config.vehicle
        #: what the node's parameters may have replaced (``~stats``)
        self.tracking = {
            "start": config.tracking.start,
            "horizontal_response_time": vehicle.horizontal_lag,
            "vertical_response_time": vehicle.vertical_response_time,
            "command_delay": vehicle.command_delay,
            "vertical_command_delay": vehicle.vertical_delay,
        }
        self.autopilot = Autopilot(config)
        rospy.loginfo(
            "curvitrack-ros: loading the compiled kernels before the first tick (the first start "
            "on a machine compiles them: ~20 s)"
        )
        self.autopilot.warm_up()
        self.period_ns = round(NSEC_PER_SEC / rate)
        self.slots = TickSlots(self.period_ns, tick_on_pose)
        self.frame_id, self.odom_timeout_ns = frame_id, round(odom_timeout * NSEC_PER_SEC)
        self.path_every = max(1, round(rate / path_rate)) if path_rate > 0 else 0
        self._lock = threading.Lock()
        self._pending: list = []
        self._pending_wall: list[float] = []  # perf_counter at each pending pose's arrival [s]
        #: wall time [s] from each pose's arrival to the published command that used it, and of
        #: each tick from its start to its command (the ~timing service; bench ros)
        self.latencies: deque[float] = deque(maxlen=TIMING_SAMPLES)
        self.tick_times: deque[float] = deque(maxlen=TIMING_SAMPLES)
        self._odometry = OdometryState()
        self._state: np.ndarray | None = None
        self._state_arrival_ns: int | None = None
        self.received: Counter[str] = Counter()
        self.dropped: Counter[str] = Counter()
        self.ticks = 0
        self.last_command: Command | None = None
        self.cmd_pub = rospy.Publisher("~cmd_vel", TwistStamped, queue_size=10)
        self.predicted_pub = rospy.Publisher("~predicted_path", PathMsg, queue_size=2)
        self.planned_pub = rospy.Publisher("~planned_path", PathMsg, queue_size=2)
        self.mode_pub = rospy.Publisher("~mode", String, queue_size=10)
        self.reference_pub = rospy.Publisher("~reference", MultiDOFJointTrajectory, queue_size=10)
        self._string = String
        rospy.Subscriber("~deck_pose", PoseStamped, self._on_deck_pose, queue_size=100)
        rospy.Subscriber("~uav_odom", Odometry, self._on_odometry, queue_size=100)
        rospy.Service("~land", Trigger, self._on_land)
        rospy.Service("~abort", Trigger, self._on_abort)
        rospy.Service("~stats", Trigger, self._on_stats)
        rospy.Service("~timing", Trigger, self._on_timing)
        self.camera: CameraInput | None = None
        if camera_input != "none":
            self._start_camera(
                camera_input, camera_config, tf_timeout, (camera_drops_rate, image_queue)
            )

    # ----------------------------------------------------------------- inputs
    def _now(self) -> float:
        return stamp_seconds(self.rospy.get_rostime())

    def _on_deck_pose(self, msg: Any) -> None:
        wall, arrival = time.perf_counter(), self._now()
        measurement = deck_measurement(msg, arrival)
        reason = None
        if msg.header.frame_id != self.frame_id:
            measurement, reason = None, f"frame {msg.header.frame_id!r}"
        elif measurement is None:
            reason = "non-finite"
        self._take("deck_pose", measurement, reason, wall)

    def _take(
        self, topic: str, measurement: PoseMeasurement | None, reason: str | None, wall: float
    ) -> None:
        """A marker pose from ``topic`` into the queue (the first of its period ticks now), or
        a message without one counted: ``dropped["TOPIC REASON"]`` with a reason, else
        ``received[topic]`` (a CameraInfo). ``wall``: its arrival (perf_counter) [s]."""
        with self._lock:
            if reason is not None:
                self.dropped[f"{topic} {reason}"] += 1
                return
            self.received[topic] += 1
            if measurement is None:
                return
            self._pending.append(measurement)
            self._pending_wall.append(wall)
            if self.camera is not None and topic != "deck_pose":
                self._publish_camera_pose(measurement)
            now_ns = self.rospy.get_rostime().to_nsec()
            if self.slots.due(now_ns, True):  # the first pose of its period: tick now
                self._tick(now_ns)

    # ----------------------------------------------------------------- camera
    def _start_camera(
        self,
        mode: CameraInputMode,
        config: CameraInputConfig | None,
        tf_timeout: float,
        rate_and_queue: tuple[float, int],
    ) -> None:
        """Subscribe the camera input, publish ``~camera_deck_pose`` (its world-frame poses)
        and ``~camera_drops`` (JSON, at ``drops_rate``; logged when they change)."""
        from geometry_msgs.msg import PoseStamped
        from std_msgs.msg import String

        rospy = self.rospy
        drops_rate, image_queue = rate_and_queue
        if not (math.isfinite(drops_rate) and drops_rate >= 0.0):
            raise InputError(
                f"parameter ~camera_drops_rate must be a finite number >= 0, got {drops_rate}"
            )
        self.camera_pose_pub = rospy.Publisher("~camera_deck_pose", PoseStamped, queue_size=10)
        self.camera_drops_pub = rospy.Publisher("~camera_drops", String, queue_size=2, latch=True)
        self._logged: tuple[dict, float] = ({}, -math.inf)
        self.camera = CameraInput(
            mode, config or CameraInputConfig(), self.frame_id, tf_timeout, self._take, self._now,
            image_queue=image_queue,
        )  # fmt: skip
        if drops_rate > 0.0:
            period = rospy.Duration.from_sec(1.0 / drops_rate)
            self._drops_timer = rospy.Timer(period, self._on_drops_timer, reset=True)

    def _publish_camera_pose(self, measurement: PoseMeasurement) -> None:
        stamp = self.rospy.Time(nsecs=round(measurement.t * NSEC_PER_SEC))
        msg = fill_pose(self._msgs["pose"](), stamp, self.frame_id, measurement)
        self.camera_pose_pub.publish(msg)

    def _on_drops_timer(self, _event: Any) -> None:
        """Publish ``~camera_drops``; log the drops when they changed (at most every
        :data:`LOG_EVERY_S` wall seconds)."""
        if self.camera is None:
            return
        report = self.camera.report()
        self.camera_drops_pub.publish(self._string(data=json.dumps(report)))
        dropped, logged_at = self._logged
        if report["dropped"] != dropped and time.monotonic() - logged_at >= LOG_EVERY_S:
            self.rospy.loginfo(
                f"curvitrack-ros: camera {report['measurements']} poses of {report['frames']} "
                f"frames; dropped {json.dumps(report['dropped'])}; last: {report['last_error']}"
            )
            self._logged = (report["dropped"], time.monotonic())

    def _on_odometry(self, msg: Any) -> None:
        arrival_ns = self.rospy.get_rostime().to_nsec()
        with self._lock:
            if msg.header.frame_id != self.frame_id:
                self.dropped[f"uav_odom frame {msg.header.frame_id!r}"] += 1
                return
            state = self._odometry.update(msg)
            if state is None:
                self.dropped["uav_odom non-finite"] += 1
                return
            self.received["uav_odom"] += 1
            self._state, self._state_arrival_ns = state, arrival_ns

    def _on_land(self, _request: Any) -> Any:
        with self._lock:
            self.autopilot.request_landing()
        return self._trigger_response(success=True, message="landing requested")

    def _on_abort(self, _request: Any) -> Any:
        with self._lock:
            self.autopilot.abort()
        return self._trigger_response(success=True, message="abort requested")

    def stats(self) -> dict[str, Any]:
        """What the node received, dropped and did (the ``~stats`` service's JSON)."""
        with self._lock:
            command = self.last_command
            return {
                "now": self._now(),
                "ticks": self.ticks,
                "received": dict(self.received),
                "dropped": dict(self.dropped),
                "mode": None if command is None else command.mode.value,
                "failures": len(self.autopilot.failures),
                "tracking": self.tracking,
            } | ({} if self.camera is None else {"camera": self.camera.report()})

    def _on_stats(self, _request: Any) -> Any:
        return self._trigger_response(success=True, message=json.dumps(self.stats()))

    def _on_timing(self, _request: Any) -> Any:
        with self._lock:
            timing = {"latency_s": list(self.latencies), "tick_s": list(self.tick_times)}
        return self._trigger_response(success=True, message=json.dumps(timing))

    # ----------------------------------------------------------------- the loop
    def spin(self) -> None:
        """Tick until shutdown: at the periods' ends, or at their opening for a pose waiting
        since the previous tick (a pose's arrival ticks in its callback)."""
        rospy = self.rospy
        condition = rospy.rostime.get_rostime_cond()
        while not rospy.is_shutdown() and rospy.get_rostime().is_zero():
            with condition:  # use_sim_time: wait for the first /clock
                condition.wait(0.05)
        while not rospy.is_shutdown():
            with self._lock:
                now_ns = rospy.get_rostime().to_nsec()
                if not self.slots.started or self.slots.jumped_back(now_ns):
                    if self.slots.started:  # the clock jumped back (a looped bag)
                        self._restart()
                    self.slots.start(now_ns)
                if self.slots.due(now_ns, bool(self._pending)):
                    self._tick(now_ns)
                wake_ns = self.slots.wake_ns(bool(self._pending))
            if now_ns < wake_ns:
                with condition:  # notified on /clock; a timed wait on the wall clock
                    condition.wait(min((wake_ns - now_ns) / NSEC_PER_SEC, 0.01))

    def _restart(self) -> None:
        """A new flight (the lock held): the clock went back, so the Autopilot, its inputs and
        the odometry start over (``Autopilot.reset``); counted in ``~stats`` as ``clock jumped
        back``."""
        self.autopilot.reset()
        self._pending, self._pending_wall = [], []
        self._odometry = OdometryState()
        self._state, self._state_arrival_ns = None, None
        self.dropped["clock jumped back"] += 1

    def _tick(self, now_ns: int) -> Command | None:
        """One tick at ROS time ``now_ns`` (the lock held; :meth:`TickSlots.due` said so): the
        Autopilot's command, or zero velocity without fresh odometry; published on ``~cmd_vel``
        and ``~mode``, and its plan on ``~reference``."""
        stamp = self.rospy.Time(nsecs=now_ns)
        t, start, arrivals = stamp_seconds(stamp), time.perf_counter(), []
        self.slots.ticked(now_ns)
        self.ticks += 1
        arrival_ns, state = self._state_arrival_ns, self._state  # set together
        age_ns = math.inf if arrival_ns is None else now_ns - arrival_ns
        command, reason = None, None
        if age_ns > self.odom_timeout_ns or state is None:  # whole ns: a replay decides alike
            reason = f"no odometry for {age_ns / NSEC_PER_SEC:.2f} s: zero velocity"
        else:
            batch, self._pending = self._pending, []
            arrivals, self._pending_wall = self._pending_wall, []
            try:
                command = self.autopilot.tick(t, state, batch)
            except InputError as error:  # nothing applied; said on ~mode
                self.dropped["tick refused"] += 1
                reason = f"input refused ({error}): zero velocity"
        self.last_command = command
        velocity, rate = (np.zeros(3), 0.0) if command is None else self._finite(command)
        self._publish_command(stamp, velocity, rate)
        done = time.perf_counter()
        self.tick_times.append(done - start)
        self.latencies.extend(done - arrival for arrival in arrivals)
        self.mode_pub.publish(self._string(data=mode_text(command, reason)))
        if command is not None:
            self._publish_reference(stamp, command)
        if command is not None and self.path_every and self.ticks % self.path_every == 0:
            self._publish_paths(stamp, command)
        return command

    def _finite(self, command: Command) -> tuple[np.ndarray, float]:
        velocity, rate = command.velocity, command.heading_rate
        if np.all(np.isfinite(velocity)) and math.isfinite(rate):
            return velocity, rate
        self.dropped["non-finite command"] += 1  # never happens: the Autopilot brakes instead
        return np.zeros(3), 0.0

    def _publish_command(self, stamp: Any, velocity: np.ndarray, rate: float) -> None:
        msg = self._msgs["twist"]()
        msg.header.stamp, msg.header.frame_id = stamp, self.frame_id
        msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = (float(v) for v in velocity)
        msg.twist.angular.z = float(rate)
        self.cmd_pub.publish(msg)

    def _path(self, stamp: Any, times, x, y, z, heading) -> Any:
        path = self._msgs["path"]()
        path.header.stamp, path.header.frame_id = stamp, self.frame_id
        for k in range(len(times)):
            pose = self._msgs["pose"]()
            pose.header.stamp = self.rospy.Time.from_sec(float(times[k]))
            pose.header.frame_id = self.frame_id
            position, orientation = pose.pose.position, pose.pose.orientation
            position.x, position.y, position.z = float(x[k]), float(y[k]), float(z[k])
            q = quaternion_from_euler_zyx(0.0, 0.0, float(heading[k]))
            orientation.x, orientation.y, orientation.z, orientation.w = q
            path.poses.append(pose)
        return path

    def _publish_reference(self, stamp: Any, command: Command) -> None:
        dt_p = self.autopilot.config.mpc.dt_p
        points = reference_points(command, dt_p, self.reference_stride)
        if points is None:  # braking: no plan
            return
        msg = fill_reference(
            self._trajectory(),
            stamp,
            self.frame_id,
            self.reference_joint,
            *points,
            self._trajectory_types,
        )
        self.reference_pub.publish(msg)

    def _publish_paths(self, stamp: Any, command: Command) -> None:
        forecast, plan = command_paths(command, self.autopilot.config.mpc.dt_p)
        if forecast is not None:
            self.predicted_pub.publish(self._path(stamp, *forecast))
        if plan is not None:
            self.planned_pub.publish(self._path(stamp, *plan))


def _flag(name: str, value: Any) -> bool:
    """A boolean parameter: a ROS bool, or the words true / false (any case)."""
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.strip().lower() in ("true", "false"):
        return value.strip().lower() == "true"
    raise InputError(f"parameter {name} must be true or false, got {value!r}")


def main(argv: list[str] | None = None) -> int:
    """Console script ``curvitrack-ros``: init the node, read its parameters, spin."""
    import sys

    argv = sys.argv if argv is None else argv
    if "--package-path" in argv[1:]:  # for ROS_PACKAGE_PATH: the launch files' package
        print(LAUNCH_FOLDER)
        return 0
    from curvitrack.ros.master import require_master

    try:
        require_master()
    except InputError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    import rospy

    rospy.init_node(NODE_NAME, argv=argv)
    try:
        chase = None  # ~chase_config set (even empty): the simulated vehicle of study chase
        if rospy.has_param("~chase_config"):
            chase = str(rospy.get_param("~chase_config") or "")
        config = autopilot_config(str(rospy.get_param("~config", "")), chase)
        given = {name: rospy.get_param(name) for name in CONFIG_PARAMETERS if rospy.has_param(name)}
        config = with_parameters(config, given)
        node = AutopilotNode(
            config,
            rate=float(rospy.get_param("~rate", DEFAULT_RATE_HZ)),
            frame_id=str(rospy.get_param("~frame_id", DEFAULT_FRAME)),
            odom_timeout=float(rospy.get_param("~odom_timeout", DEFAULT_ODOM_TIMEOUT)),
            path_rate=float(rospy.get_param("~path_rate", DEFAULT_PATH_RATE_HZ)),
            tick_on_pose=_flag("~tick_on_pose", rospy.get_param("~tick_on_pose", True)),
            reference_stride=rospy.get_param("~reference_stride", DEFAULT_REFERENCE_STRIDE),
            reference_joint=str(rospy.get_param("~reference_joint", DEFAULT_REFERENCE_JOINT)),
            camera_input=camera_input_mode(rospy.get_param("~camera_input", "none")),
            camera_config=camera_settings(str(rospy.get_param("~camera_config", "") or ""), chase),
            tf_timeout=float(rospy.get_param("~tf_timeout", DEFAULT_TF_TIMEOUT)),
            camera_drops_rate=float(rospy.get_param("~camera_drops_rate", DEFAULT_DROPS_RATE)),
            image_queue=rospy.get_param("~image_queue", DEFAULT_IMAGE_QUEUE),
        )
    except (InputError, ValueError, TypeError) as error:
        rospy.logfatal(f"curvitrack-ros: {error}")
        print(f"error: {error}", file=sys.stderr)
        return 2
    rule = "at a pose's arrival or the period's end" if node.slots.tick_on_pose else "on the grid"
    rospy.loginfo(
        f"curvitrack-ros: ticking at {1e9 / node.period_ns:g} Hz ({rule}) in {node.frame_id}"
    )
    tracking = node.tracking
    rospy.loginfo(
        f"curvitrack-ros: tracking start {tracking['start']!r}, response times "
        f"{tracking['horizontal_response_time']:g} s horizontal, "
        f"{tracking['vertical_response_time']:g} s vertical, command delay "
        f"{tracking['command_delay']:g} s ({tracking['vertical_command_delay']:g} s vertical)"
    )
    if node.camera is not None:
        rospy.loginfo(
            f"curvitrack-ros: camera input {node.camera.mode} (tf {node.frame_id} <- the "
            f"header's frame, waited for {node.camera.tf.timeout:g} s)"
        )
    node.spin()
    return 0
