"""The safety campaign: many chase attempts of one configuration, for rates of rare failures.

A landing controller is judged by its rare failures: with no crash in n attempts the crash rate
is bounded (95 %, one-sided) only below 1 - 0.05^(1/n), 0.6 % for n = 500, and 3000 attempts
bound it below 0.1 %. The campaign runs the chase study's attempts (:mod:`curvitrack.studies.
chase_study`: same protocol, same per-attempt seeds, outcomes by the first landing) of one
configuration, :class:`SafetyConfig`, on the study engine with its store, so a campaign of hours
is resumed where it stopped and extended with a larger ``--attempts`` on the same ``--out``.

It reports per method the crash, miss and abort rates with exact Clopper-Pearson upper bounds
(:func:`~curvitrack.studies.statistics.clopper_pearson_upper`) and the distributions (p50, p95,
p99, histograms) of the touchdown speed relative to the deck (every touchdown on the deck), the
touchdown's horizontal distance from the deck centre, and the time to land (first landing's start
to touchdown, successes). Definitions: docs/studies.md, "Safety campaign".
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Unpack

import numpy as np
from pydantic import Field

from curvitrack.errors import InputError
from curvitrack.io.markdown import markdown_table
from curvitrack.studies.chase_study import (
    OFF_DECK,
    AttemptRecord,
    ChaseStudyConfig,
    ChaseStudyResult,
    attempt_key,
    replay_command,
    run_chase_study,
    write_attempts_csv,
)
from curvitrack.studies.session import StudyOptions
from curvitrack.studies.statistics import clopper_pearson_upper

#: the failure outcomes whose rates the campaign bounds (chase_study.classify).
FAILURES = ("crashed", "missed", "aborted")
PERCENTILES = (50, 95, 99)
#: distribution name -> (unit, what the record holds).
DISTRIBUTIONS = {
    "touchdown_speed": ("m/s", "downward speed relative to the deck at a touchdown on it"),
    "touchdown_offset": ("m", "horizontal distance of a touchdown from the deck centre"),
    "time_to_land": ("s", "first landing's start to touchdown, successful attempts"),
}


class SafetyConfig(ChaseStudyConfig):
    """The campaign's one configuration: the chase study's fields, with its own defaults."""

    attempts: int = Field(3000, ge=1, description="attempts per method (3000: a 0.1 % bound)")
    #: at 4 m/s, the sweep's middle speed (docs/studies.md)
    chase_defaults: ClassVar[dict[str, Any]] = {
        **ChaseStudyConfig.chase_defaults,
        "speed": 4.0,
    }
    confidence: float = Field(
        0.95, gt=0.0, lt=1.0, description="one-sided confidence of the rate bounds"
    )


@dataclass(frozen=True)
class Rate:
    """Events in trials, their share and its exact upper bound."""

    events: int
    trials: int
    upper: float

    @property
    def share(self) -> float:
        return self.events / self.trials


@dataclass(frozen=True)
class MethodSafety:
    """One method's rates and distributions (samples in attempt order)."""

    method: str
    attempts: int
    rates: dict[str, Rate]
    samples: dict[str, np.ndarray]

    def percentiles(self, name: str) -> dict[str, float]:
        values = self.samples[name]
        return {
            f"p{q}": float(np.percentile(values, q)) if values.size else math.nan
            for q in PERCENTILES
        }

    def as_json(self) -> dict:
        return {
            "attempts": self.attempts,
            **{
                f"{outcome}_rate": {"events": r.events, "share": r.share, "upper_bound": r.upper}
                for outcome, r in self.rates.items()
            },
            **{
                name: {"unit": unit, "n": int(self.samples[name].size), **self.percentiles(name)}
                for name, (unit, _) in DISTRIBUTIONS.items()
            },
        }


def samples(records: list[AttemptRecord]) -> dict[str, np.ndarray]:
    """The three distributions' samples of one method's attempts."""
    touchdowns = [r for r in records if r.touchdown_speed is not None]
    return {
        "touchdown_speed": np.array([r.touchdown_speed for r in touchdowns], dtype=float),
        "touchdown_offset": np.array([r.contact_offset for r in touchdowns], dtype=float),
        "time_to_land": np.array(
            [r.time_to_land for r in records if r.time_to_land is not None], dtype=float
        ),
    }


def method_safety(method: str, records: list[AttemptRecord], confidence: float) -> MethodSafety:
    n = len(records)
    rates = {}
    for outcome in FAILURES:
        k = sum(r.outcome == outcome for r in records)
        rates[outcome] = Rate(k, n, clopper_pearson_upper(k, n, confidence))
    return MethodSafety(method, n, rates, samples(records))


@dataclass
class SafetyResult:
    config: SafetyConfig
    study: ChaseStudyResult
    methods: dict[str, MethodSafety]

    def as_json(self) -> dict:
        return {
            "confidence": self.config.confidence,
            **{m: s.as_json() for m, s in self.methods.items()},
        }


def run_safety(config: SafetyConfig, **options: Unpack[StudyOptions]) -> SafetyResult:
    """Run (resume) the campaign into the study store of ``options["out"]`` (required: the
    report names the stored attempts to replay) and reduce it (``options``:
    :class:`~curvitrack.studies.session.StudyOptions`)."""
    if options.get("out") is None:
        raise InputError("a safety campaign needs an output folder (out) for its study store")
    study = run_chase_study(config, **options)
    methods = {m: method_safety(m, study.records[m], config.confidence) for m in study.records}
    return SafetyResult(config, study, methods)


def _pct(value: float) -> str:
    return f"{100 * value:.3g} %"


def safety_markdown(result: SafetyResult, out: str | Path | None = None) -> str:
    """The rates table, the distributions table and the attempts that crashed or missed the
    deck (with the command that replays each, for the study in ``out``)."""
    c = result.config
    level = f"{100 * c.confidence:g} %"
    from curvitrack.studies.ladder import chase_rung

    lines = [
        f"# Safety campaign: {c.chase.vessel} at {c.chase.speed:g} m/s, conditions {chase_rung(c)} "
        f"(sea state {c.chase.sea_state}), seed {c.seed}",
        "",
    ]
    rates_header = (
        "method",
        "attempts",
        "crashed",
        "missed",
        "aborted",
        f"crash rate, {level} upper bound",
        "miss rate, bound",
        "abort rate, bound",
    )
    rates = [
        (
            m,
            s.attempts,
            s.rates["crashed"].events,
            s.rates["missed"].events,
            s.rates["aborted"].events,
            *(f"{_pct(s.rates[o].share)}, < {_pct(s.rates[o].upper)}" for o in FAILURES),
        )
        for m, s in result.methods.items()
    ]
    lines += [markdown_table(rates_header, rates), ""]
    distributions = [
        (
            m,
            f"{name} [{unit}]",
            s.samples[name].size,
            *("-" if math.isnan(v) else f"{v:.3f}" for v in s.percentiles(name).values()),
        )
        for m, s in result.methods.items()
        for name, (unit, _) in DISTRIBUTIONS.items()
    ]
    header = ("method", "quantity", "n", *(f"p{q}" for q in PERCENTILES))
    lines.append(markdown_table(header, distributions))
    return "\n".join(lines + _failure_lines(result, out)) + "\n"


def _failure_lines(result: SafetyResult, out: str | Path | None) -> list[str]:
    """The crashed and missed attempts, one row each (none: a line saying so)."""
    failed = [
        r for records in result.study.records.values() for r in records if r.outcome in OFF_DECK
    ]
    if not failed:
        return ["", "No attempt crashed or missed the deck."]
    lines = [
        "",
        "Attempts that crashed or missed the deck (fly one again with its whole log: "
        "`curvitrack study replay`):",
        "",
    ]
    rows = []
    for r in failed:
        key = attempt_key(result.config.chase.speed, r.index, r.method)
        offset = "-" if r.contact_offset is None else f"{r.contact_offset:.2f}"
        command = f"`{replay_command(out, key)}`" if out is not None else key
        rows.append((r.method, r.index, r.outcome, offset, f"{r.landing_time:.2f}", command))
    header = (
        "method",
        "attempt",
        "outcome",
        "contact from deck centre [m]",
        "landing request [s]",
        "replay",
    )
    return [*lines, markdown_table(header, rows)]


def write_histograms(path: Path, result: SafetyResult) -> Path:
    """One panel per distribution, every method's histogram in it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from curvitrack.plotting import save_figure

    fig, axes = plt.subplots(1, len(DISTRIBUTIONS), figsize=(5.5 * len(DISTRIBUTIONS), 4.0))
    for ax, (name, (unit, meaning)) in zip(axes, DISTRIBUTIONS.items(), strict=True):
        for m, s in result.methods.items():
            values = s.samples[name]
            if values.size:
                p = s.percentiles(name)
                ax.hist(values, bins=30, alpha=0.5, label=f"{m} (n {values.size}, "
                        f"p95 {p['p95']:.2f})")  # fmt: skip
        ax.set_xlabel(f"{name.replace('_', ' ')} [{unit}]")
        ax.set_ylabel("attempts")
        ax.set_title(meaning, fontsize=9)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    return save_figure(fig, path, dpi=110)


def write_safety_outputs(out: str | Path, result: SafetyResult) -> dict[str, Path]:
    """``safety.md``, ``safety.json``, ``safety_histograms.png`` and ``attempts.csv`` (each
    atomically)."""
    from curvitrack.io.files import write_text

    folder = Path(out)
    payload = {"config": result.config.model_dump(mode="json"), **result.as_json()}
    return {
        "table": write_text(folder / "safety.md", safety_markdown(result, folder)),
        "results": write_text(folder / "safety.json", json.dumps(payload, indent=2) + "\n"),
        "histograms": write_histograms(folder / "safety_histograms.png", result),
        "attempts": write_attempts_csv(folder / "attempts.csv", result.study),
    }
