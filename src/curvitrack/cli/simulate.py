"""``curvitrack simulate``: one vessel run with waves and sensors, written as CSV logs; with
``--uav`` the Autopilot's chase flown over it (the closed loop of ``study chase``)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from curvitrack.cli.camera_options import CAMERA_PARAMETERS, camera_option, camera_values
from curvitrack.cli.conditions_option import (
    conditions_option,
    resolve_conditions,
    sea_state_option,
)
from curvitrack.cli.study_options import on_command_line
from curvitrack.cli.vehicle_options import VEHICLE_PARAMETERS, vehicle_options, vehicle_values
from curvitrack.configbase import require_finite
from curvitrack.errors import InputError


def _names(text: str) -> list[str]:
    return [name.strip() for name in text.split(",") if name.strip()]


@click.command()
@click.option(
    "--scenario",
    required=True,
    help="Path: figure8, triangle or lawnmower; or a real-world preset of the paper: land-board "
    "(up to 5 m/s), towed-dinghy (up to 2 m/s), usv-5m (up to 3 m/s), which fix the vessel.",
)
@click.option(
    "--vessel",
    default="wamv",
    show_default=True,
    help="Vessel preset (wamv, wamv-gazebo11, otter, fast, ...).",
)
@click.option("--speed", type=float, required=True, help="Commanded speed [m/s].")
@click.option("--duration", type=float, required=True, help="Simulated time [s].")
@click.option(
    "--seed", type=int, default=0, show_default=True, help="Seed of waves and sensor noise."
)
@conditions_option
@sea_state_option
@click.option(
    "--sensors",
    "sensor_names",
    default="apriltag,uvdar,gnss,imu",
    show_default=True,
    help="Comma-separated sensors to simulate (empty: truth only).",
)
@click.option(
    "--out",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="Folder for truth.csv and one CSV per sensor.",
)
@click.option(
    "--force",
    is_flag=True,
    help="Write into a folder that is not empty: replaces a previous run's files and removes "
    "its sensor logs that this run does not write; other files are kept.",
)
@click.option(
    "--bag",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also write the run as a ROS 1 bag (NAME.bag) or a ROS 2 MCAP file (NAME.mcap): "
    "/truth, /apriltag/deck_pose, /uvdar/deck_pose, /gnss/position; with --uav /truth and the "
    "curvitrack-ros node's topics (docs/ros.md).",
)
@click.option(
    "--uav",
    is_flag=True,
    help="Also fly the Autopilot's chase over the vessel (the closed loop of `study chase`: the "
    "UAV starts following, its camera's AprilTag poses feed the Autopilot); writes uav.csv, "
    "commands.csv and camera.csv (one row per camera frame), apriltag.csv holds the poses the "
    "Autopilot took; a touchdown or crash ends the run.",
)
@click.option(
    "--landing-time",
    type=float,
    default=None,
    help="With --uav: request the landing at this time [s] (default: follow only).",
)
@click.option(
    "--predictor",
    default="curvitrack",
    show_default=True,
    help="With --uav: the Autopilot's USV predictor.",
)
@vehicle_options
@camera_option
@click.option("--quiet", is_flag=True, help="No progress bar.")
def simulate(
    scenario: str,
    vessel: str,
    speed: float,
    duration: float,
    seed: int,
    conditions_name: str,
    sea_state: str | None,
    sensor_names: str,
    out: Path,
    force: bool,
    bag: Path | None,
    uav: bool,
    landing_time: float | None,
    predictor: str,
    vehicle_interface: str | None,
    vehicle_tau: float | None,
    odometry_noise: float | None,
    camera: str | None,
    quiet: bool,
) -> None:
    """Simulate a vessel following a path in waves, with the deck sensors.

    --conditions picks the rung of the ladder (ideal: waves only; vrx, rough: wind, gusts,
    current, planar wave forces and the UAV's localisation error in the camera logs).

    Writes OUT/truth.csv (pose log plus vx, vy, vz, heading_rate, roll, pitch, surge, sway),
    one log per sensor (apriltag.csv, uvdar.csv: pose logs of the detections seen by a camera
    on a UAV following the deck; gnss.csv, imu.csv: communicated vessel data) and run.json with
    the settings. Same seed, same files. OUT must be empty or new (or give --force), so that
    no sensor log of an earlier run is left beside the new truth.

    --uav flies the Autopilot over the vessel instead (docs/ros.md): truth.csv at its control
    ticks, apriltag.csv the marker poses it took, uav.csv the UAV's pose, commands.csv its
    velocity commands, camera.csv one row per camera frame (detected or why not, truth and
    measurement), run.json the settings and the outcome. --vehicle-interface, --vehicle-tau
    and --odometry-noise pick the simulated UAV and its odometry (docs/simulator.md, "Vehicle
    interfaces"); --camera render renders and detects each camera frame (docs/simulator.md,
    "The rendered camera in the loop").
    """
    from curvitrack.io.files import check_output_folder, write_text
    from curvitrack.io.sensor_logs import sensor_file_name
    from curvitrack.prediction.measurements import SENSOR_NAMES
    from curvitrack.sim.real_world import REAL_WORLD_SCENARIOS
    from curvitrack.sim.world import VesselSimConfig, check_duration

    rung = resolve_conditions(conditions_name, sea_state)
    require_finite("--speed", speed, positive=True)
    require_finite("--duration", duration, positive=True)
    try:
        check_duration(duration, VesselSimConfig())
    except InputError as error:
        raise InputError(f"--duration: {error}") from None
    if seed < 0:
        raise InputError(f"--seed must be >= 0, got {seed}")
    names = _names(sensor_names)
    context = click.get_current_context()
    if not uav:
        for name in ("landing_time", "predictor", *VEHICLE_PARAMETERS, *CAMERA_PARAMETERS):
            if on_command_line(context, name):
                raise InputError(f"--{name.replace('_', '-')} needs --uav")
    elif on_command_line(context, "sensor_names"):
        raise InputError("--sensors: with --uav the sensors are the Autopilot's (its camera's "
                         "AprilTag poses); leave --sensors out")  # fmt: skip
    unknown = [name for name in names if name not in SENSOR_NAMES]
    if unknown:
        raise InputError(
            f"--sensors: unknown sensor(s) {', '.join(unknown)}; "
            f"valid sensors: {', '.join(SENSOR_NAMES)}"
        )
    check_output_folder(out)
    if bag is not None:
        from curvitrack.io.bags import BAG_SUFFIXES
        from curvitrack.io.files import check_output_file

        if bag.suffix not in BAG_SUFFIXES:
            raise InputError(f"--bag {bag}: the name must end in .bag (ROS 1) or .mcap")
        check_output_file(bag)
    if out.is_dir() and any(out.iterdir()) and not force:
        held = sorted(path.name for path in out.iterdir())
        raise InputError(
            f"--out {out}: folder is not empty ({', '.join(held[:5])}"
            f"{', ...' if len(held) > 5 else ''}); choose a new folder or give --force"
        )
    vehicle = vehicle_values(vehicle_interface, vehicle_tau, odometry_noise)
    vehicle |= camera_values(camera)
    if uav:
        written, outcome = _fly(
            scenario, vessel, speed, duration, seed, rung, landing_time, predictor, out, bag,
            quiet, vehicle,
        )  # fmt: skip
        names = ["apriltag"] if "apriltag" in written else []
    else:
        written, outcome = (
            _vessel_run(scenario, vessel, speed, duration, seed, rung, names, out, bag, quiet),
            None,
        )
    if scenario in REAL_WORLD_SCENARIOS:
        vessel = REAL_WORLD_SCENARIOS[scenario][1]
    settings = {
        "scenario": scenario,
        "vessel": vessel,
        "speed": speed,
        "duration": duration,
        "seed": seed,
        "conditions": conditions_name,
        "sea_state": rung.sea_state,
        "sensors": names,
    }
    if outcome is not None:
        settings |= {"uav": True, "landing_time": landing_time, "predictor": predictor}
        settings |= {"vehicle_interface": vehicle_interface or "mrs"} | vehicle
        settings["outcome"] = outcome
    written["settings"] = write_text(out / "run.json", json.dumps(settings, indent=2) + "\n")
    stale = [out / sensor_file_name(name) for name in SENSOR_NAMES if name not in names]
    if not uav:
        stale += [out / name for name in FLIGHT_FILES]
    for path in stale:
        path.unlink(missing_ok=True)
    for name, path in written.items():
        click.echo(f"{name:>9}: {path}")


#: the files only ``--uav`` writes (removed from OUT by a vessel-only run)
FLIGHT_FILES = ("uav.csv", "commands.csv", "camera.csv")


def _vessel_run(scenario, vessel, speed, duration, seed, rung, names, out, bag, quiet) -> dict:
    """The vessel and its sensors (no UAV): truth.csv, one CSV per sensor, the bag."""
    from curvitrack.io.poselog import write_pose_log
    from curvitrack.io.sensor_logs import write_sensor_folder
    from curvitrack.sim.real_world import REAL_WORLD_SCENARIOS, simulate_real_world
    from curvitrack.sim.real_world_config import RealWorldConfig
    from curvitrack.sim.sensors import simulate_sensors
    from curvitrack.sim.world import VesselSimConfig, simulate_vessel

    sim_config = VesselSimConfig(disturbances=rung.disturbances)
    if scenario in REAL_WORLD_SCENARIOS:
        truth = simulate_real_world(
            scenario, speed, duration, seed, rung.sea_state, RealWorldConfig(vessel_sim=sim_config)
        )
    else:
        truth = simulate_vessel(
            scenario, vessel, speed, duration, seed, rung.sea_state, config=sim_config,
            progress=not quiet,
        )  # fmt: skip
    written = {"truth": write_pose_log(out / "truth.csv", truth.to_pose_log())}
    logs = {}
    if names:
        logs = simulate_sensors(truth, names=names, seed=seed, localisation=rung.localisation)
        written.update(write_sensor_folder(out, logs))
    if bag is not None:
        from curvitrack.ros.sim_bags import write_simulation_bag

        written["bag"] = write_simulation_bag(bag, truth.to_pose_log(), logs)
    return written


def chase_of(scenario, vessel, speed, duration, rung, landing_time, vehicle=None):
    """The chase of ``simulate --uav``: the study's closed loop (``ChaseConfig`` defaults, the
    UAV starting while following, AprilTag poses only) over this vessel run, with the rung's
    disturbances and localisation error and the ``ChaseConfig`` fields ``vehicle`` of the
    vehicle options and ``--camera`` (:func:`~curvitrack.cli.vehicle_options.vehicle_values`,
    :func:`~curvitrack.cli.camera_options.camera_values`); an InputError names what the
    vehicles cannot fly, or the camera extra a rendered camera lacks."""
    from curvitrack.cli.camera_options import check_camera
    from curvitrack.cli.vehicle_options import check_vehicle_values
    from curvitrack.configbase import build_config, merge_values
    from curvitrack.sim.chase_config import ChaseConfig, check_chase
    from curvitrack.sim.real_world import REAL_WORLD_SCENARIOS
    from curvitrack.sim.scenarios import SCENARIOS

    valid = (*SCENARIOS, *REAL_WORLD_SCENARIOS)
    if scenario not in valid:
        raise InputError(f"unknown scenario {scenario!r}; valid scenarios: {', '.join(valid)}")
    if landing_time is not None:
        require_finite("--landing-time", landing_time, non_negative=True)
    values = ChaseConfig().model_dump()
    values.update(
        scenario=scenario, vessel=vessel, speed=speed, duration=duration,
        sea_state=rung.sea_state, uav_start="following", landing_time=landing_time,
        sensors=("apriltag",), localisation=rung.localisation.model_dump(),
    )  # fmt: skip
    values["vessel_sim"]["disturbances"] = rung.disturbances.model_dump()
    values = merge_values(values, vehicle or {})
    config = build_config(ChaseConfig, values, source="simulate --uav")
    check_vehicle_values(vehicle or {}, config.vehicle_interface)
    check_chase(config)
    check_camera(config.camera)
    return config


def _fly(
    scenario, vessel, speed, duration, seed, rung, landing_time, predictor, out, bag, quiet,
    vehicle,
):  # fmt: skip
    """The chase over the vessel (``--uav``): its logs, the bag; (files, outcome)."""
    from tqdm import tqdm

    from curvitrack.io.poselog import write_pose_log
    from curvitrack.io.table import write_table
    from curvitrack.prediction.registry import check_method
    from curvitrack.ros.convert import PATH_RATE_HZ
    from curvitrack.sim.closed_loop import run_chase
    from curvitrack.sim.flight_record import FlightRecorder

    check_method(predictor)  # one line naming the valid ones, before the run
    config = chase_of(scenario, vessel, speed, duration, rung, landing_time, vehicle)
    bar_format = "{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]"
    with tqdm(total=duration, disable=quiet, desc="chase", bar_format=bar_format) as bar:
        recorder = FlightRecorder(bar)
        result = run_chase(config, predictor, seed, on_tick=recorder)
    truth = recorder.truth_log()
    written = {"truth": write_pose_log(out / "truth.csv", truth)}
    marker = recorder.marker_log()
    if marker is not None:
        written["apriltag"] = write_pose_log(out / "apriltag.csv", marker)
    written["uav"] = write_pose_log(out / "uav.csv", recorder.uav_log())
    written["commands"] = write_table(out / "commands.csv", recorder.commands_columns())
    if result.camera_frames is not None:
        written["camera"] = _write_camera_frames(out / "camera.csv", result.camera_frames)
    if bag is not None:
        from curvitrack.ros.sim_bags import write_simulation_bag

        every = max(1, round(config.control_rate / PATH_RATE_HZ))
        written["bag"] = write_simulation_bag(
            bag, truth, {}, recorder, path_every=every, dt_p=config.mpc.dt_p
        )
    contact = result.contact
    outcome = {
        "end": "time" if contact is None else contact.kind,
        "success": result.success,
        "offset_m": None if contact is None else contact.offset,
        "simulated_s": float(result.t[-1]) if len(result.t) else 0.0,
        "ticks": len(recorder.t),
    }
    return written, outcome


def _write_camera_frames(path: Path, frames) -> Path:
    """The camera's per-frame record (:class:`~curvitrack.sim.camera_record.CameraFrames`) as
    a CSV: one row per frame, its columns' names."""
    import numpy as np

    from curvitrack.io.table import write_rows

    columns = frames.columns()
    cells = [np.asarray(values).tolist() for values in columns.values()]
    return write_rows(path, list(columns), zip(*cells, strict=True))
