"""Command-line options shared by the prediction commands: tuned-default overrides, horizons,
methods and the bounds of a prediction run."""

from __future__ import annotations

import click
import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from curvitrack.configbase import Config
from curvitrack.errors import InputError

#: ``--lateral-drag``: CurviTrack's Ky/m for the vessel at hand.
lateral_drag_option = click.option(
    "--lateral-drag",
    type=float,
    default=None,
    help="Fix CurviTrack's Ky/m [1/s] (the paper's fixed form: no online calibration, no "
    "adaptive noise), e.g. from the hull's sway damping (docs/prediction.md). Without it "
    "CurviTrack learns Ky/m from the poses.",
)


def predictor_overrides(lateral_drag: float | None) -> dict[str, dict]:
    """Config fields per method from the options above (empty: the tuned defaults)."""
    if lateral_drag is None:
        return {}
    from curvitrack.configbase import require_finite

    ky = require_finite("--lateral-drag", lateral_drag, non_negative=True)
    return {"curvitrack": {"lateral_drag_per_s": ky, "adaptive": False}}


class PredictionLimits(Config):
    """Bounds of the prediction commands (``predict``, ``evaluate``, ``study realdata``), checked
    before any work with an error that names the option."""

    max_horizon_s: float = Field(
        600.0,
        gt=0.0,
        description="longest horizon [s]: 10 minutes, far beyond any useful forecast of a "
        "turning vessel; a longer one makes the models diverge (the UKF overflows at ~1000 s)",
    )
    max_output_rows: int = Field(
        10_000_000,
        ge=1,
        description="largest predict output, log rows x horizons (~1 GB of CSV, ~0.5 GB in "
        "memory), so that a mistyped `--horizons 1e6` is an error, not minutes and gigabytes",
    )


#: the limits in force (documented in the README's command-line section).
LIMITS = PredictionLimits()


def parse_horizon_option(text: str) -> NDArray[np.float64]:
    """``--horizons``: comma-separated seconds, each finite, > 0 and <= the maximum horizon."""
    from curvitrack.studies.prediction_metrics import parse_horizons

    try:
        horizons = parse_horizons(text)
    except InputError as error:
        raise InputError(f"--horizons: {error}") from None
    too_long = horizons[horizons > LIMITS.max_horizon_s]
    if too_long.size:
        raise InputError(
            f"--horizons: {too_long[0]:g} s is longer than the maximum horizon "
            f"{LIMITS.max_horizon_s:g} s"
        )
    return horizons


#: ``--horizons``: how far ahead the predictor is scored or asked (:func:`parse_horizon_option`)
horizons_option = click.option(
    "--horizons",
    default="1,2",
    show_default=True,
    help=f"Comma-separated horizons [s], each at most {LIMITS.max_horizon_s:g} s.",
)

#: ``--every``: how often a prediction is scored
every_option = click.option(
    "--every",
    type=float,
    default=0.0,
    show_default=True,
    help="Score at most one prediction per EVERY seconds (0: every row) [s].",
)


def check_output_size(rows: int, horizons: int, source: str) -> None:
    """Refuse a prediction output of more than ``max_output_rows`` (rows x horizons)."""
    total = rows * horizons
    if total > LIMITS.max_output_rows:
        raise InputError(
            f"{source}: {rows} rows x {horizons} horizons = {total} predictions, more than the "
            f"maximum {LIMITS.max_output_rows}; give fewer horizons or a shorter log"
        )


def parse_methods_option(text: str, option: str = "--methods") -> list[str]:
    """Comma-separated predictor names, each known; at least one."""
    from curvitrack.prediction.registry import METHODS, check_method

    try:
        names = [check_method(name.strip()) for name in text.split(",") if name.strip()]
    except InputError as error:
        raise InputError(f"{option}: {error}") from None
    if not names:
        raise InputError(f"{option}: give at least one method of {', '.join(METHODS)}")
    return list(dict.fromkeys(names))
