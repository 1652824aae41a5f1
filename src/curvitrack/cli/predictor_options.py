"""Command-line options that change a predictor's tuned defaults (shared by the studies)."""

from __future__ import annotations

import click

#: ``--lateral-drag``: CurviTrack's Ky/m for the vessel at hand.
lateral_drag_option = click.option(
    "--lateral-drag",
    type=float,
    default=None,
    help="CurviTrack's Ky/m [1/s] instead of the tuned default (a WAM-V's), e.g. the hull's "
    "sway damping Yv / (m + m_y) (docs/prediction.md).",
)


def predictor_overrides(lateral_drag: float | None) -> dict[str, dict]:
    """Config fields per method from the options above (empty: the tuned defaults)."""
    if lateral_drag is None:
        return {}
    from curvitrack.configbase import require_finite

    ky = require_finite("--lateral-drag", lateral_drag, non_negative=True)
    return {"curvitrack": {"lateral_drag_per_s": ky}}
