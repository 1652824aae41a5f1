"""``--conditions`` and ``--sea-state``: the ladder of conditions shared by the simulating commands
(rungs in :mod:`curvitrack.sim.conditions`)."""

from __future__ import annotations

import click


def conditions_option_with(default: str):
    """``--conditions``: the rung of the ladder, with ``default`` when it is not given."""
    return click.option(
        "--conditions",
        "conditions_name",
        default=default,
        show_default=True,
        help="Ladder of conditions fixed in advance: ideal (waves only), vrx (VRX example world: "
        "wind, gusts, current, wave forces, UAV localisation error), rough (docs/simulator.md).",
    )


#: ``--conditions`` of the simulating commands; ``ideal`` keeps every earlier result.
conditions_option = conditions_option_with("ideal")

#: ``--sea-state``: the waves, replacing the rung's.
sea_state_option = click.option(
    "--sea-state",
    default=None,
    help="Wave preset (calm, vrx-task, moderate, rough); replaces the rung's waves "
    "[default: the rung's, vrx-task for ideal and vrx].",
)


def resolve_conditions(name: str, sea_state: str | None):
    """The rung ``name`` with its waves replaced by ``sea_state`` (None: the rung's); an unknown
    rung or sea state is an :class:`~curvitrack.errors.InputError` naming the valid ones."""
    from curvitrack.sim.conditions import conditions

    return conditions(name).with_sea_state(sea_state)
