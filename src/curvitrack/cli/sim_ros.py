"""``curvitrack sim-ros``: one chase of the study with our simulator as a ROS 1 node, against the
``curvitrack-ros`` node (docs/ros.md)."""

from __future__ import annotations

import json

import click

from curvitrack.cli.camera_options import camera_option, camera_values, check_camera
from curvitrack.cli.conditions_option import conditions_option
from curvitrack.cli.study_options import given_options, on_command_line
from curvitrack.cli.vehicle_options import check_vehicle_values, vehicle_options, vehicle_values


@click.command("sim-ros")
@click.option(
    "--config",
    "config_path",
    default="",
    help="Chase study TOML (ChaseStudyConfig; empty: its defaults); give the autopilot node the "
    "same ~chase_config.",
)
@click.option("--attempt", type=int, default=0, show_default=True, help="The study's attempt.")
@click.option("--landing-time", type=float, default=None, help="Override the request time [s].")
@conditions_option
@click.option("--sea-state", default=None, help="Override the study's sea state (e.g. calm).")
@click.option("--speed", type=float, default=None, help="Override the vessel speed [m/s].")
@click.option(
    "--real-time-factor",
    type=float,
    default=1.0,
    show_default=True,
    help="Simulated / wall time; 0: lock-step with the autopilot's ticks (--rate).",
)
@click.option("--rate", type=float, default=50.0, show_default=True, help="Autopilot ~rate [Hz].")
@click.option("--autopilot", default="/curvitrack", show_default=True, help="Autopilot node.")
@camera_option
@click.option("--timeout", type=float, default=60.0, show_default=True, help="Wait for it [s].")
@vehicle_options
def sim_ros(
    config_path, attempt, landing_time, conditions_name, sea_state, speed, real_time_factor, rate,
    autopilot, timeout, camera, vehicle_interface, vehicle_tau, odometry_noise,
) -> None:  # fmt: skip
    """Run one chase of `study chase` over ROS: publish /clock, the marker pose and the UAV's
    odometry, fly the autopilot's cmd_vel; print the outcome as JSON. Needs a roscore.
    --vehicle-interface picks the simulated UAV; --odometry-noise is added to the published
    odometry's velocity; --camera render publishes camera images and tf instead of the marker
    pose (run the node with _camera_input:=image)."""
    from curvitrack.configbase import build_config, load_config, merge_values, require_finite
    from curvitrack.errors import InputError
    from curvitrack.ros.master import require_master
    from curvitrack.sim.chase_config import check_chase
    from curvitrack.sim.conditions import conditions
    from curvitrack.studies.chase_study import ChaseStudyConfig
    from curvitrack.studies.ladder import chase_values

    study = load_config(ChaseStudyConfig, config_path) if config_path else ChaseStudyConfig()
    overrides = {"sea_state": sea_state, "speed": speed}
    values = study.model_dump()
    if on_command_line(click.get_current_context(), "conditions_name"):
        # a rung given: its waves and pushes
        values = merge_values(values, chase_values(conditions(conditions_name)))
    values = merge_values(values, {"chase": given_options(overrides)})
    vehicle = vehicle_values(vehicle_interface, vehicle_tau, odometry_noise)
    values = merge_values(values, {"chase": vehicle} if vehicle else {})
    values = merge_values(values, {"chase": camera_values(camera)})
    study = build_config(ChaseStudyConfig, values, source="sim-ros")
    check_vehicle_values(vehicle, study.chase.vehicle_interface)
    if attempt < 0:
        raise InputError(f"--attempt must be >= 0, got {attempt}")
    require_finite("--rate", rate, positive=True)
    require_finite("--real-time-factor", real_time_factor, non_negative=True)
    request = study.landing_time(attempt) if landing_time is None else landing_time
    config = study.chase_config(require_finite("--landing-time", request, non_negative=True))
    check_chase(config)  # before ROS: a chase the vehicles cannot fly
    check_camera(config.camera)
    require_master()

    import rospy

    from curvitrack.ros.sim_node import SIM_NODE_NAME, SimNode

    rospy.set_param("/use_sim_time", True)
    rospy.init_node(SIM_NODE_NAME, disable_signals=True)
    node = SimNode(config, study.seed + attempt, autopilot, real_time_factor or None, rate)
    node.wait_for_autopilot(timeout)
    result = node.run()
    click.echo(json.dumps(result.summary() | {"landing_time_s": request, "attempt": attempt}))
    rospy.signal_shutdown("sim-ros done")
