"""``curvitrack identify-vehicle``: the vehicle's velocity response time and command delay from a
log of commanded and achieved velocity, as lines for the autopilot's ``[vehicle]`` config.

See docs/vehicle-identification.md.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import click

from curvitrack.errors import InputError

if TYPE_CHECKING:  # the command line imports numpy and scipy only when it runs
    from curvitrack.control.vehicle_identification import AxisFit, VehicleIdentification
    from curvitrack.io.velocity_log import VelocityLog

#: inputs that are bags (io.bags reads them), not CSV logs
_BAG_SUFFIXES = (".bag", ".mcap", ".db3")


def _number(value: float | None, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def format_table(result: VehicleIdentification) -> str:
    """Markdown table: axis, tau, delay, RMS, R^2 and the status; below it, why each axis that
    is not ok is not."""
    from curvitrack.io.markdown import markdown_table

    header = ("axis", "tau [s]", "delay [s]", "RMS [m/s]", "R^2", "status")
    rows = [
        (
            fit.axis,
            _number(fit.response_time),
            _number(fit.delay),
            _number(fit.rms),
            _number(fit.r_squared),
            fit.status,
        )
        for fit in result.axes
    ]
    lines = [markdown_table(header, rows)]
    lines += [f"{fit.axis}: {fit.message}" for fit in result.axes if not fit.usable]
    return "\n".join(lines)


def _missing(name: str, fits: list[AxisFit]) -> str:
    reasons = ", ".join(f"{fit.axis} {fit.status}" for fit in fits)
    return f"# {name}: not identified ({reasons}, see above)"


def vehicle_lines(result: VehicleIdentification) -> str:
    """The ``[vehicle]`` lines of an autopilot config (VehicleLimits' fields), each value with
    the axes it comes from; a field no axis gives is a comment saying why."""
    x, y, z = result.axes
    lines = ["[vehicle]"]
    if result.horizontal_response_time is None:
        lines.append(_missing("horizontal_response_time", [x, y]))
    else:
        sources = ", ".join(f"{f.axis} {_number(f.response_time)}" for f in (x, y) if f.usable)
        lines.append(
            f"horizontal_response_time = {result.horizontal_response_time:.3f}   # {sources}"
        )
    if result.vertical_response_time is None:
        lines.append(_missing("vertical_response_time", [z]))
    else:
        lines.append(f"vertical_response_time = {result.vertical_response_time:.3f}")
    if result.command_delay is None:
        lines.append(_missing("command_delay", list(result.axes)))
    else:
        horizontal = [f for f in (x, y) if f.usable] or [z]
        sources = ", ".join(f"{f.axis} {_number(f.delay)}" for f in horizontal)
        lines.append(f"command_delay = {result.command_delay:.3f}   # the largest of {sources}")
    if result.vertical_command_delay is not None:
        lines.append(f"vertical_command_delay = {result.vertical_command_delay:.3f}   # z")
    lines += _equivalent_lines(result)
    lines += [f"# warning: {warning}" for warning in result.warnings]
    return "\n".join(lines)


def _equivalent_lines(result: VehicleIdentification) -> list[str]:
    """The delay-free alternative, commented out (docs/vehicle-identification.md)."""
    horizontal = result.equivalent_horizontal_response_time
    vertical = result.equivalent_vertical_response_time
    if horizontal is None and vertical is None:
        return []
    lines = [
        "# or the delay-free equivalent lags, for a response that is not a lag behind a delay",
        "# (they fly the simulated PX4 loop better than its fit above): try both in simulation",
    ]
    if horizontal is not None:
        lines.append(f"# horizontal_response_time = {horizontal:.3f}")
    if vertical is not None:
        lines.append(f"# vertical_response_time = {vertical:.3f}")
    return [*lines, "# command_delay = 0.0", "# vertical_command_delay = 0.0"]


def _read_log(log: Path, command_topic: str | None, velocity_topic: str | None) -> VelocityLog:
    """The CSV log, or the bag's topics when they are given."""
    from curvitrack.io.velocity_log import read_bag_velocity_log, read_velocity_log

    if command_topic is None and velocity_topic is None:
        if log.is_dir() or log.suffix in _BAG_SUFFIXES:
            raise InputError(
                f"{log}: a bag needs --command-topic and --velocity-topic (e.g. "
                "--command-topic /uav/cmd_vel --velocity-topic /uav/odom)"
            )
        return read_velocity_log(log)
    if command_topic is None or velocity_topic is None:
        raise InputError("a bag needs both --command-topic and --velocity-topic")
    return read_bag_velocity_log(log, command_topic, velocity_topic)


@click.command("identify-vehicle")
@click.argument("log", type=click.Path(path_type=Path))
@click.option(
    "--command-topic",
    default=None,
    help="Bag input: the velocity command topic (geometry_msgs/TwistStamped or Twist, world "
    "frame), e.g. /uav/cmd_vel.",
)
@click.option(
    "--velocity-topic",
    default=None,
    help="Bag input: the achieved velocity topic (nav_msgs/Odometry, twist in its child frame, "
    "or TwistStamped in the world frame), e.g. /uav/odom.",
)
@click.option(
    "--config",
    "config_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="TOML of IdentificationConfig fields: search ranges and thresholds (default: the "
    "defaults; docs/vehicle-identification.md).",
)
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of the table.")
def identify_vehicle(
    log: Path,
    command_topic: str | None,
    velocity_topic: str | None,
    config_path: Path | None,
    as_json: bool,
) -> None:
    """Fit a first-order lag with delay, dv/dt = (c(t - d) - v) / tau, to each axis of LOG and
    print tau and d per axis and the [vehicle] lines of an autopilot config.

    LOG is a CSV t,command_vx,command_vy,command_vz,vx,vy,vz [s, m/s, world frame], or a ROS bag
    (.bag, ROS 2 bag folder, .db3, .mcap) with --command-topic and --velocity-topic.
    """
    from curvitrack.configbase import load_config
    from curvitrack.control.vehicle_identification import identify_vehicle as identify
    from curvitrack.control.vehicle_identification_config import IdentificationConfig

    config = (
        IdentificationConfig()
        if config_path is None
        else load_config(IdentificationConfig, config_path)
    )
    velocity_log = _read_log(log, command_topic, velocity_topic)
    try:
        result = identify(velocity_log.t, velocity_log.command, velocity_log.velocity, config)
    except InputError as error:
        raise InputError(f"{log}: {error}") from None
    if not any(fit.usable for fit in result.axes):
        reasons = "; ".join(f"{fit.axis}: {fit.message}" for fit in result.axes)
        raise InputError(f"{log}: no axis identified: {reasons}")
    skipped = velocity_log.skipped.summary() if velocity_log.skipped.total else None
    if as_json:
        summary = {"log": str(log), "skipped": skipped} | result.as_dict()
        click.echo(json.dumps(summary, indent=2))
        return
    grid = "resampled on a uniform grid" if result.resampled else "uniform"
    click.echo(
        f"{log}: {result.samples} samples, step {result.sample_time * 1e3:.1f} ms ({grid})"
        + (f"; {skipped}" if skipped else "")
    )
    click.echo(format_table(result))
    click.echo("")
    click.echo("# paste into the autopilot config (AutopilotSettings.vehicle, VehicleLimits):")
    click.echo(vehicle_lines(result))
