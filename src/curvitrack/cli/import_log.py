"""``curvitrack import-log``: recorded vessel tables (usv-csv, kvlcc2) -> pose logs.

See docs/real-data.md.
"""

from __future__ import annotations

from pathlib import Path

import click

from curvitrack.cli.import_nmea import convert_all
from curvitrack.io.poselog import PoseLog
from curvitrack.io.vessel_tables import VESSEL_FORMATS, read_vessel_table

#: format -> file pattern of a folder input.
_PATTERNS = {"usv-csv": "*.csv", "kvlcc2": "*.dat"}


@click.command("import-log")
@click.argument("inputs", nargs=-1, required=True)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(VESSEL_FORMATS),
    required=True,
    help="usv-csv: time,lon,lat,heading(deg from north); kvlcc2: MARIN SIMMAN .dat",
)
@click.option(
    "--out",
    "-o",
    required=True,
    help="output CSV for one input file; a folder for several inputs or a folder input",
)
@click.option(
    "--repeated-time",
    type=click.Choice(["auto", "skip", "uniform"]),
    default="auto",
    show_default=True,
    help="kvlcc2 only: skip repeated times or rebuild a uniform clock",
)
def import_log(inputs, fmt, out, repeated_time) -> None:
    """Convert recorded vessel tables to pose logs t,x,y,z,heading in local ENU."""
    options = {"repeated_time": repeated_time} if fmt == "kvlcc2" else {}

    def convert(source: Path) -> tuple[PoseLog, str]:
        result = read_vessel_table(source, fmt, **options)
        return result.log, result.summary()

    convert_all(tuple(inputs), out, (_PATTERNS[fmt],), convert)
