"""``curvitrack study replay``: one stored attempt of a chase or safety study flown again, with
its whole log (the failures a campaign reports)."""

from __future__ import annotations

from pathlib import Path

import click

from curvitrack.errors import InputError


@click.command()
@click.option(
    "--out",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="The study's output folder (its study.sqlite).",
)
@click.option("--key", default=None, help="The attempt's key, e.g. 4ms/0000115/lkf12.")
@click.option("--attempt", type=int, default=None, help="The attempt's index (with --method).")
@click.option("--method", default=None, help="The attempt's predictor (with --attempt).")
@click.option(
    "--log",
    "log_folder",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Folder for ticks.csv, replay.md and replay.png [default: OUT/replay/KEY].",
)
def replay(
    out: Path, key: str | None, attempt: int | None, method: str | None, log_folder: Path | None
) -> None:
    """Fly one stored attempt again and write its log: the mission's timeline, every control
    tick and a figure. The outcome is checked against the stored one. Without --key or
    --attempt, lists the attempts that crashed or missed the deck, with their commands."""
    from curvitrack.io.files import check_output_folder
    from curvitrack.studies.chase_study import replay_command
    from curvitrack.studies.replay import failure_keys, key_of, replay_attempt, write_replay

    if key is not None and (attempt is not None or method is not None):
        raise InputError("give --key, or --attempt with --method, not both")
    if (attempt is None) != (method is None):
        raise InputError("--attempt and --method go together")
    if attempt is not None and method is not None:
        if attempt < 0:
            raise InputError(f"--attempt must be >= 0, got {attempt}")
        key = key_of(out, attempt, method)
    if key is None:
        failures = failure_keys(out)
        click.echo(f"{len(failures)} attempts crashed or missed the deck in {out}")
        for failed in failures:
            click.echo(f"  {replay_command(out, failed)}")
        return
    folder = log_folder if log_folder is not None else out / "replay" / key.replace("/", "-")
    check_output_folder(folder)
    result = replay_attempt(out, key)
    written = write_replay(folder, result)
    click.echo((folder / "replay.md").read_text(), nl=False)
    for name, path in written.items():
        click.echo(f"{name:>10}: {path}")
    if not result.reproduced:
        raise click.ClickException(
            f"attempt {key} ended {result.record.outcome!r} now, stored {result.stored.outcome!r}"
        )
