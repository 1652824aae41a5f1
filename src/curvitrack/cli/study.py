"""``curvitrack study NAME``: the paper's studies, one subcommand each (imported on first use)."""

from __future__ import annotations

import click

from curvitrack.cli import LazyGroup

#: study name -> "module:attribute" of its click command.
STUDIES: dict[str, str] = {
    "prediction": "curvitrack.cli.study_prediction:prediction",
    "chase": "curvitrack.cli.study_chase:chase",
    "realdata": "curvitrack.cli.study_realdata:realdata",
    "generalization": "curvitrack.cli.study_generalization:generalization",
    "heave": "curvitrack.cli.study_heave:heave",
    "safety": "curvitrack.cli.study_safety:safety",
    "replay": "curvitrack.cli.study_replay:replay",
    "vehicles": "curvitrack.cli.study_vehicles:vehicles",
    "camera": "curvitrack.cli.study_camera:camera",
    "compare": "curvitrack.cli.study_compare:compare",
}


@click.group(cls=LazyGroup, lazy_commands=STUDIES)
def study() -> None:
    """Reproduce one of the paper's studies in the simulator."""
