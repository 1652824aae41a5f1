"""The report of a safety campaign's stored attempts, without running any: a campaign of hours or
days (docs/studies.md, "Safety campaign") is looked at while it runs, or after it stopped.

The store is opened read-only, so this runs beside the campaign's client. Attempts finish out
of order (the engine starts the costliest of each block first), so each method is reported on
its *prefix*: every attempt below the first one not stored yet. The rates and distributions of
a prefix are those of a campaign of that many attempts (attempt i does not depend on the
others), so an interim report is the final report of a shorter campaign, not a biased sample of
the attempts that happened to finish.
"""

from __future__ import annotations

import time
from pathlib import Path

from curvitrack.configbase import build_config
from curvitrack.errors import InputError
from curvitrack.sim.chase_log import ChaseResult
from curvitrack.studies.chase_study import (
    AttemptRecord,
    ChaseStudyResult,
    attempt_key,
    summarise,
)
from curvitrack.studies.replay import study_class
from curvitrack.studies.safety import SafetyConfig, SafetyResult, method_safety
from curvitrack.studies.store import StudyStore, read_store


def stored_prefixes(store: StudyStore, speed: float, methods: list[str]) -> dict[str, int]:
    """Per method, how many of its first attempts are all stored (0: attempt 0 is not)."""
    done = store.done()
    prefixes = {}
    for method in methods:
        n = 0
        while attempt_key(speed, n, method) in done:
            n += 1
        prefixes[method] = n
    return prefixes


def stored_safety(
    folder: str | Path, *, methods: list[str] | None = None, attempts: int | None = None
) -> tuple[SafetyResult, dict[str, int]]:
    """The campaign stored in ``folder`` reduced as :func:`~curvitrack.studies.safety.
    run_safety` reduces a finished one, each method on its stored prefix (at most ``attempts``
    attempts); also each method's number of stored attempts.

    Raises:
        InputError: no store or not a safety campaign's; a method in ``methods`` with no stored
            attempt; no method whose attempt 0 is stored yet.
    """
    start = time.perf_counter()
    folder = Path(folder)
    source = f"{folder} (its stored configuration)"
    with read_store(folder) as (store, stored):
        if study_class(stored, source) is not SafetyConfig:
            raise InputError(f"{folder}: not a safety campaign (study safety writes one)")
        speed = float(stored["chase"]["speed"])
        stored_counts = store.done_per_method()
        present = list(stored_counts)
        unknown = [m for m in methods or [] if m not in present]
        if unknown:
            raise InputError(
                f"--methods: no attempt of {', '.join(unknown)} is stored in {folder} (stored: "
                f"{', '.join(present) or 'none'})"
            )
        chosen = methods or present
        prefixes = stored_prefixes(store, speed, chosen)
        counted = {
            m: min(n, attempts) if attempts is not None else n for m, n in prefixes.items() if n
        }
        if not counted:
            raise InputError(f"{folder}: no method's attempt 0 is stored yet; report later")
        payloads: dict[str, list[tuple[AttemptRecord, ChaseResult | None]]] = {
            m: [row.payload for row in store.rows(attempt_key(speed, i, m) for i in range(n))]
            for m, n in counted.items()
        }
    values = {**stored, "attempts": max(counted.values()), "methods": list(counted)}
    config = build_config(SafetyConfig, values, source=source)
    records = {m: [record for record, _ in p] for m, p in payloads.items()}
    examples = {m: run for m, p in payloads.items() for _, run in p if run is not None}
    study = ChaseStudyResult(
        config,
        records,
        {m: summarise(m, r) for m, r in records.items()},
        examples,
        time.perf_counter() - start,
    )
    safety = {m: method_safety(m, r, config.confidence) for m, r in records.items()}
    return SafetyResult(config, study, safety), {m: stored_counts[m] for m in counted}
