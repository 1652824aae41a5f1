"""One stored attempt of a chase or safety study run again with its whole log: what a failure did.

A study keeps one row per attempt (outcome and metrics, :mod:`curvitrack.studies.store`) and the
whole run of one example attempt only. Every attempt is seeded (seed = base seed + index, the
landing request drawn from it), so the stored configuration and the attempt's index are enough
to fly it again: :func:`replay_attempt` does, and checks that the outcome is the stored one (it
differs only when the code changed since the study ran). The outputs are the run's ticks
(``ticks.csv``), the mission's timeline with the contact (``replay.md``) and a figure
(``replay.png``: the paths from above, and distance, height and marker age against time).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from curvitrack.configbase import build_config
from curvitrack.errors import InputError
from curvitrack.io.markdown import markdown_table
from curvitrack.sim.chase_log import ChaseResult
from curvitrack.studies.chase_study import (
    OFF_DECK,
    STUDY_EXTENT,
    AttemptRecord,
    ChaseStudyConfig,
    attempt_key,
    describe,
    run_attempt,
)
from curvitrack.studies.safety import SafetyConfig
from curvitrack.studies.store import Row, read_store

#: The study configurations a store can hold attempts of (the chase study's kind of attempt).
_STUDIES: tuple[type[ChaseStudyConfig], ...] = (SafetyConfig, ChaseStudyConfig)


@dataclass(frozen=True)
class Replay:
    """A stored attempt (``stored``) and its run again (``record``, ``run``)."""

    folder: Path
    stored: Row
    record: AttemptRecord
    run: ChaseResult

    @property
    def reproduced(self) -> bool:
        """Whether the run again ended as the stored attempt did."""
        return self.record.outcome == self.stored.outcome

    @property
    def exact(self) -> bool:
        """Whether every stored metric but the wall time came out the same (the same code)."""
        _, metrics = describe((self.record, None))
        return all(
            metrics[name] == value for name, value in self.stored.metrics.items() if name != "wall"
        )

    @property
    def verdict(self) -> str:
        """How the run again compares with the stored attempt, in words."""
        if not self.reproduced:
            return (
                f"NOT reproduced: stored {self.stored.outcome!r}; the code changed since the "
                "study ran"
            )
        if self.exact:
            return "reproduced exactly"
        return "same outcome; some metrics differ: the code changed since the study ran"


def study_class(stored: Mapping[str, Any], source: str) -> type[ChaseStudyConfig]:
    """The configuration class of the study whose stored fields (all but the extent fields,
    :data:`~curvitrack.studies.chase_study.STUDY_EXTENT`, which older stores kept in part) are
    ``stored``; an InputError when it is not a chase-type study of this curvitrack version."""

    def fields(study: type[ChaseStudyConfig]) -> set[str]:
        return set(study.model_fields) - set(STUDY_EXTENT)

    names = set(stored) - set(STUDY_EXTENT)
    for study in _STUDIES:
        if names == fields(study):
            return study
    closest = min(_STUDIES, key=lambda study: len(fields(study) ^ names))
    if len(fields(closest) & names) < len(fields(closest)) // 2:
        raise InputError(f"{source}: not a chase or safety study (only theirs can be replayed)")
    missing, unknown = sorted(fields(closest) - names), sorted(names - fields(closest))
    raise InputError(
        f"{source}: a {closest.__name__} of another curvitrack version (missing fields "
        f"{missing or 'none'}, unknown fields {unknown or 'none'}); replay it with that version"
    )


def study_config(stored: Mapping[str, Any], index: int, source: str) -> ChaseStudyConfig:
    """The study configuration a store holds, with enough attempts for attempt ``index``."""
    study = study_class(stored, source)
    return build_config(study, {**stored, "attempts": index + 1}, source=source)


def replay_attempt(folder: str | Path, key: str) -> Replay:
    """Fly the stored attempt ``key`` of the study in ``folder`` again, with its whole log."""
    folder = Path(folder)
    source = f"{folder} (its stored configuration)"
    with read_store(folder) as (store, stored_config):
        study_class(stored_config, source)  # a chase-type study, before anything else
        done = store.done()
        if key not in done:
            shown = ", ".join(sorted(done)[:3]) or "none"
            raise InputError(f"{store.path}: no finished attempt {key!r} (stored: {shown}, ...)")
        (row,) = store.rows([key])
    index = row.metrics.get("index")
    if not isinstance(index, int):
        raise InputError(f"{store.path}: attempt {key!r} has no attempt index in its metrics")
    config = study_config(stored_config, index, source)
    record, run = run_attempt(config, row.method, index, keep_run=True)
    if run is None:  # keep_run=True keeps it
        raise RuntimeError(f"the run of attempt {key} was not kept")
    return Replay(folder, row, record, run)


def key_of(folder: str | Path, index: int, method: str) -> str:
    """The key of attempt ``index`` of ``method`` in the study stored in ``folder``."""
    with read_store(folder) as (_, stored_config):
        chase = stored_config.get("chase")
        speed = chase.get("speed") if isinstance(chase, dict) else None
    if not isinstance(speed, int | float):
        raise InputError(f"{folder}: not a chase or safety study (no vessel speed stored)")
    return attempt_key(float(speed), index, method)


def failure_keys(folder: str | Path) -> list[str]:
    """Keys of the stored attempts that crashed or missed the deck (the ones to look at)."""
    with read_store(folder) as (store, _):
        return store.keys_with(OFF_DECK)


def replay_markdown(replay: Replay) -> str:
    """The attempt's summary, the mission's timeline and how the run ended."""
    record, run, stored = replay.record, replay.run, replay.stored
    lines = [
        f"# Attempt {stored.key}: {record.outcome} ({replay.verdict})",
        "",
        f"Method {record.method}, attempt {record.index}, seed {record.seed}; landing requested "
        f"at {record.landing_time:.2f} s, simulated {record.simulated:.2f} s.",
        "",
    ]
    header = (
        "t [s]",
        "event",
        "detail",
        "distance to deck centre [m]",
        "UAV height above deck [m]",
        "marker age [s]",
    )
    timeline = []
    for event in run.events:
        k = min(int(np.searchsorted(run.t, event.t)), len(run.t) - 1)
        timeline.append(
            (
                f"{event.t:.2f}",
                event.kind,
                event.detail,
                f"{run.distance[k]:.2f}",
                f"{_height_above_deck(run)[k]:.2f}",
                f"{run.marker_age[k]:.2f}",
            )
        )
    lines.append(markdown_table(header, timeline))
    contact = run.contact
    lines.append("")
    if contact is None:
        lines.append("The run ended by time, without contact.")
    else:
        lines.append(
            f"Contact at {contact.t:.2f} s: {contact.kind}, {contact.offset:.2f} m from the deck "
            f"centre, vertical speed {contact.vertical_speed:.2f} m/s "
            f"({'success' if contact.success else 'not a success'})."
        )
    return "\n".join(lines) + "\n"


def _height_above_deck(run: ChaseResult) -> np.ndarray:
    """The UAV origin's height above the deck centre [m] per tick (the gear is the mission's
    ``gear_height`` below it)."""
    return run.uav[:, 2] - run.deck[:, 2]


def write_replay(folder: str | Path, replay: Replay) -> dict[str, Path]:
    """``ticks.csv``, ``replay.md`` and ``replay.png`` in ``folder`` (each atomically)."""
    from curvitrack.io.files import write_text
    from curvitrack.io.table import write_table

    folder = Path(folder)
    run = replay.run
    columns = {
        "t": run.t,
        **{f"uav_{a}": run.uav[:, i] for i, a in enumerate("xyz")},
        **{f"deck_{a}": run.deck[:, i] for i, a in enumerate("xyz")},
        "distance": run.distance,
        "height_above_deck": _height_above_deck(run),
        "vessel_heading_rate": run.vessel_heading_rate,
        "marker_age": run.marker_age,
        "mpc_solve_time": run.solve_time,
    }
    return {
        "ticks": write_table(folder / "ticks.csv", columns),
        "timeline": write_text(folder / "replay.md", replay_markdown(replay)),
        "figure": write_replay_figure(folder / "replay.png", replay),
    }


def write_replay_figure(path: Path, replay: Replay) -> Path:
    """The paths from above, and the last landing's distance, height and marker age."""
    from curvitrack.plotting import new_figure, save_figure
    from curvitrack.studies.chase_figures import draw_attempt_paths

    run, record = replay.run, replay.record
    fig, (top, side) = new_figure(2, width=6.0, height=5.0)
    draw_attempt_paths(top, run, f"{record.method}, attempt {record.index}: {record.outcome}")
    start = record.started if record.started is not None else record.landing_time
    shown = run.t >= start - 3.0
    t = run.t[shown]
    side.plot(t, run.distance[shown], label="distance to deck centre [m]")
    side.plot(t, _height_above_deck(run)[shown], label="UAV height above deck [m]")
    side.plot(t, np.minimum(run.marker_age[shown], 2.0), label="marker age [s] (max 2)")
    for event in run.events:
        if event.t >= start - 3.0:
            side.axvline(event.t, color="0.6", lw=0.8, ls="--")
            side.annotate(event.kind, (event.t, 1.0), xycoords=("data", "axes fraction"),
                          rotation=90, va="top", ha="right", fontsize=7)  # fmt: skip
    side.set_xlabel("t [s]")
    side.grid(True, alpha=0.3)
    side.legend(fontsize=7, loc="upper left")
    return save_figure(fig, path)
