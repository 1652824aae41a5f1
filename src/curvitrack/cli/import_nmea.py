"""``curvitrack import-nmea``: NMEA 0183 logs -> pose logs in local ENU (docs/real-data.md)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Literal

import click

from curvitrack.configbase import build_config, require_finite
from curvitrack.errors import InputError
from curvitrack.io.files import check_output_file, check_output_folder
from curvitrack.io.geodesy import GeodeticPoint
from curvitrack.io.nmea import MIN_FIX, NmeaConfig, read_nmea
from curvitrack.io.poselog import PoseLog, write_pose_log

#: suffixes stripped from an input's name to name its output ``<stem>.csv``.
_SUFFIXES = (".nmea.txt", ".nmea", ".txt", ".log")


def output_stem(path: Path) -> str:
    """``run1.nmea.txt`` -> ``run1``."""
    name = path.name
    for suffix in _SUFFIXES:
        if name.lower().endswith(suffix):
            return name[: -len(suffix)]
    return path.stem


def expand_inputs(inputs: tuple[str, ...], patterns: tuple[str, ...]) -> list[Path]:
    """Input files: each file as given, each folder's files matching ``patterns`` (sorted)."""
    files: list[Path] = []
    for item in inputs:
        path = Path(item)
        if path.is_dir():
            found = sorted({p for pattern in patterns for p in path.glob(pattern) if p.is_file()})
            if not found:
                raise InputError(f"{path}: folder holds no files matching {', '.join(patterns)}")
            files.extend(found)
        elif path.is_file():
            files.append(path)
        else:
            raise InputError(f"{path}: input file not found")
    return files


def output_paths(files: list[Path], out: str, single_input_is_file: bool) -> list[Path]:
    """One output per input: ``out`` itself for one input file, else ``out/<stem>.csv``.

    Several outputs need a folder: an ``out`` that is an existing file or ends in ``.csv`` is an
    error (it would become a folder named like a file).
    """
    target = Path(out)
    if single_input_is_file and len(files) == 1 and not target.is_dir():
        return [check_output_file(target)]
    if target.suffix.lower() == ".csv" or (target.exists() and not target.is_dir()):
        inputs = f"{len(files)} inputs" if len(files) > 1 else "a folder input"
        raise InputError(
            f"--out {out}: with {inputs} the output must be a folder, not a file name; "
            "give a folder (one <name>.csv per input)"
        )
    check_output_folder(target)
    paths = [target / f"{output_stem(f)}.csv" for f in files]
    repeated = sorted({p.name for p in paths if paths.count(p) > 1})
    if repeated:
        raise InputError(f"several inputs would write the same output(s): {', '.join(repeated)}")
    return paths


def convert_all(
    inputs: tuple[str, ...],
    out: str,
    patterns: tuple[str, ...],
    convert: Callable[[Path], tuple[PoseLog, str]],
) -> None:
    """Convert each input file to a pose log and print its summary; one input fails loudly.

    With several inputs a failing file is reported and the others are still written; the
    command then fails with an :class:`InputError` naming the first failure.
    """
    files = expand_inputs(inputs, patterns)
    single_file = len(inputs) == 1 and Path(inputs[0]).is_file()
    targets = output_paths(files, out, single_file)
    failures = []
    for source, target in zip(files, targets, strict=True):
        try:
            log, summary = convert(source)
        except InputError as error:
            if len(files) == 1:
                raise
            message = str(error) if str(source) in str(error) else f"{source}: {error}"
            failures.append(message)
            click.echo(f"FAILED: {message}", err=True)
            continue
        write_pose_log(target, log)
        click.echo(f"{source} -> {target}")
        click.echo("  " + summary.replace("\n", "\n  "))
    if failures:
        raise InputError(f"{len(failures)} of {len(files)} inputs failed; first: {failures[0]}")


def _parse_offset(text: str) -> float | Literal["auto"] | None:
    if text.lower() == "none":
        return None
    if text.lower() == "auto":
        return "auto"
    try:
        return require_finite("--heading-offset", float(text))
    except ValueError:
        raise InputError(
            f"--heading-offset must be 'auto', 'none' or degrees, got {text!r}"
        ) from None


def _parse_origin(text: str | None) -> GeodeticPoint | tuple[float, float] | None:
    if text is None:
        return None
    parts = text.split(",")
    if len(parts) not in (2, 3):
        raise InputError(f"--origin must be LAT,LON or LAT,LON,H, got {text!r}")
    values = [
        require_finite(f"--origin {name}", part)
        for name, part in zip(("lat", "lon", "h"), parts, strict=False)
    ]
    return GeodeticPoint(*values) if len(values) == 3 else (values[0], values[1])


@click.command("import-nmea")
@click.argument("inputs", nargs=-1, required=True)
@click.option(
    "--out",
    "-o",
    required=True,
    help="output CSV for one input file; a folder for several inputs or a folder input",
)
@click.option(
    "--heading-offset",
    default="none",
    show_default=True,
    help="'auto' (estimate COG - HDT while moving), 'none', or degrees added to HDT",
)
@click.option(
    "--min-fix",
    type=click.Choice(list(MIN_FIX)),
    default="gps",
    show_default=True,
    help="lowest GGA fix kept (rtk-fixed = quality 4 only, rtk-float = 4 or 5)",
)
@click.option(
    "--min-speed",
    type=float,
    default=None,
    help="speed over which COG is used for --heading-offset auto [m/s] (default 0.5)",
)
@click.option("--origin", default=None, help="ENU origin LAT,LON[,H] (default: the first kept fix)")
@click.option(
    "--pattern",
    multiple=True,
    default=("*.nmea.txt", "*.nmea"),
    show_default=True,
    help="file patterns of a folder input",
)
def import_nmea(inputs, out, heading_offset, min_fix, min_speed, origin, pattern) -> None:
    """Convert NMEA 0183 logs (GGA, HDT, RMC/VTG) to pose logs t,x,y,z,heading in local ENU."""
    offset = _parse_offset(heading_offset)
    values = {"min_fix": min_fix}
    if min_speed is not None:
        values["offset_min_speed"] = require_finite("--min-speed", min_speed, non_negative=True)
    config = build_config(NmeaConfig, values, source="import-nmea options")
    where = _parse_origin(origin)

    def convert(source: Path) -> tuple[PoseLog, str]:
        result = read_nmea(source, origin=where, heading_offset=offset, config=config)
        return result.log, result.summary()

    convert_all(tuple(inputs), out, tuple(pattern), convert)
