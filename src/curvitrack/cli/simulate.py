"""``curvitrack simulate``: one vessel run with waves and sensors, written as CSV logs."""

from __future__ import annotations

import json
from pathlib import Path

import click

from curvitrack.cli.conditions_option import (
    conditions_option,
    resolve_conditions,
    sea_state_option,
)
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
    "/truth, /apriltag/deck_pose, /uvdar/deck_pose, /gnss/position (docs/ros.md).",
)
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
    """
    from curvitrack.io.files import check_output_folder, write_text
    from curvitrack.io.poselog import write_pose_log
    from curvitrack.io.sensor_logs import sensor_file_name, write_sensor_folder
    from curvitrack.sim.real_world import REAL_WORLD_SCENARIOS, RealWorldConfig, simulate_real_world
    from curvitrack.sim.sensors import SENSOR_NAMES, simulate_sensors
    from curvitrack.sim.world import VesselSimConfig, simulate_vessel

    rung = resolve_conditions(conditions_name, sea_state)
    require_finite("--speed", speed, positive=True)
    require_finite("--duration", duration, positive=True)
    if seed < 0:
        raise InputError(f"--seed must be >= 0, got {seed}")
    names = _names(sensor_names)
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
    sim_config = VesselSimConfig(disturbances=rung.disturbances)
    if scenario in REAL_WORLD_SCENARIOS:
        truth = simulate_real_world(
            scenario,
            speed,
            duration,
            seed,
            rung.sea_state,
            RealWorldConfig(vessel_sim=sim_config),
        )
        vessel = REAL_WORLD_SCENARIOS[scenario][1]
    else:
        truth = simulate_vessel(
            scenario,
            vessel,
            speed,
            duration,
            seed,
            rung.sea_state,
            config=sim_config,
            progress=not quiet,
        )
    written = {"truth": write_pose_log(out / "truth.csv", truth.to_pose_log())}
    logs = {}
    if names:
        logs = simulate_sensors(truth, names=names, seed=seed, localisation=rung.localisation)
        written.update(write_sensor_folder(out, logs))
    if bag is not None:
        from curvitrack.io.bags import write_simulation_bag

        written["bag"] = write_simulation_bag(bag, truth.to_pose_log(), logs)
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
    written["settings"] = write_text(out / "run.json", json.dumps(settings, indent=2) + "\n")
    stale = [out / sensor_file_name(name) for name in SENSOR_NAMES if name not in names]
    for path in stale:
        path.unlink(missing_ok=True)
    for name, path in written.items():
        click.echo(f"{name:>9}: {path}")
