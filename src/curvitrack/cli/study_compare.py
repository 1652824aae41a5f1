"""``curvitrack study compare BASE NEW``: whether two study outputs hold the same numbers
(:mod:`curvitrack.studies.result_diff`)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click


@click.command()
@click.argument("base", type=click.Path(file_okay=False, path_type=Path))
@click.argument("new", type=click.Path(file_okay=False, path_type=Path))
@click.option(
    "--ignore",
    "ignored",
    default="config",
    show_default=True,
    help="Comma-separated JSON keys not compared (empty: compare every key).",
)
@click.option("--json", "as_json", is_flag=True, help="Print each file's status as JSON.")
def compare(base: Path, new: Path, ignored: str, as_json: bool) -> None:
    """Compare every JSON file of BASE with the same file of NEW, value by value (e.g. two
    `reproduce --out` folders, before and after a change that should change no result); wall
    times and the --ignore keys are skipped. Exit code 1 when a number differs or a file is in
    only one of them."""
    from curvitrack.studies.result_diff import all_equal, compare_outputs, comparison_markdown

    keys = tuple(key.strip() for key in ignored.split(",") if key.strip())
    results = compare_outputs(base, new, keys)
    if as_json:
        rows = {str(r.path): {"status": r.status, "differences": r.differences} for r in results}
        click.echo(json.dumps(rows, indent=2))
    else:
        click.echo(comparison_markdown(results, keys))
    if not all_equal(results):
        sys.exit(1)
