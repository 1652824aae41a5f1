"""A study's engine and store, opened together: what every study runner shares.

A study runner (``run_chase_study``, ``run_vehicle_study``, ``run_camera_study``,
``run_prediction_study``, the generalization study's evaluator) takes the same keyword options,
:class:`StudyOptions`: where its attempts run (``engine``, or a new one for ``workers`` /
``scheduler``: :mod:`curvitrack.studies.engine`), where they are stored (``out``, the folder of
the study's SQLite store, resumed unless ``restart``: :mod:`curvitrack.studies.store`) and whether
a progress bar is shown. :func:`study_session` opens both for one study configuration and yields
a :class:`StudySession` whose :meth:`StudySession.run` runs a list of attempts on them.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypedDict, Unpack

from curvitrack.studies.engine import Attempt, Describe, Engine, engine_for
from curvitrack.studies.store import StudyStore, open_store


class StudyOptions(TypedDict, total=False):
    """Where and how a study runs (every key optional).

    Keys:
        workers: local worker processes (None: the core count; 1: in this process).
        scheduler: the address of a running Dask cluster ("tcp://HOST:PORT") instead.
        engine: an engine already open (e.g. one for all the studies of ``reproduce``); then
            ``workers`` and ``scheduler`` are not used.
        out: the folder of the study's store (None: a temporary store, removed afterwards).
        restart: discard the attempts stored in ``out`` instead of resuming from them.
        progress: show a progress bar (default True).
    """

    workers: int | None
    scheduler: str | None
    engine: Engine | None
    out: str | Path | None
    restart: bool
    progress: bool


@dataclass(frozen=True)
class StudySession:
    """An open engine and store of one study configuration (:func:`study_session`)."""

    engine: Engine
    store: StudyStore
    progress: bool

    def run(
        self,
        attempts: Sequence[Attempt],
        describe: Describe,
        *,
        desc: str,
        shared: Any = None,
        tally: Sequence[str] = (),
    ) -> list[Any]:
        """:meth:`Engine.run` of ``attempts`` on this session's store: the payloads in the order
        of ``attempts``, the stored ones read back, the others run and stored."""
        return self.engine.run(
            attempts, self.store, describe, desc=desc, progress=self.progress, shared=shared,
            tally=tally,
        )  # fmt: skip


@contextmanager
def study_session(
    config: Mapping[str, Any], *, extent: Iterable[str] = (), **options: Unpack[StudyOptions]
) -> Iterator[StudySession]:
    """The engine and the store (``out``) of the study whose configuration (JSON-able) is
    ``config``; ``extent``: its top-level fields that only set which attempts run (a store of
    fewer attempts is extended, :func:`~curvitrack.studies.store.open_store`)."""
    with (
        engine_for(
            options.get("engine"), options.get("workers"), options.get("scheduler")
        ) as engine,
        open_store(
            options.get("out"), config, restart=options.get("restart", False), extent=extent
        ) as store,
    ):
        yield StudySession(engine, store, options.get("progress", True))
