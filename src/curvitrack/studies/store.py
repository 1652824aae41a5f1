"""The study store: one SQLite file (stdlib :mod:`sqlite3`, WAL mode) per study output folder.

One row per finished attempt, written by the client (never by a worker) as each result arrives,
in its own transaction: a ``kill -9`` of the client or of a worker at any moment loses at most
the attempts in flight, and SQLite's journal keeps the file consistent (docs/studies.md, "Study
store and resume").

Columns of ``attempts``: ``key`` (the attempt's unique name in the study; results are read back
in the order the study lists its keys), ``config_hash`` (SHA-256 of the stored configuration),
``seed`` (the attempt's own seed), ``method``, ``speed`` [m/s], ``rung`` (sea state or rung,
whatever the study varies), ``outcome`` ("error" for an attempt that raised: it is run again on
resume), ``metrics`` (JSON, for people and SQL queries), ``log_path`` (the attempt's log: the
traceback of a failed attempt) and ``payload`` (the pickled result the study's tables are built
from, so a resumed study gives bitwise the same tables as an uninterrupted one).

The ``meta`` table holds the study's configuration as JSON. Opening a store whose configuration
differs is refused naming the first changed field, unless ``restart`` (the old store is removed).
Fields that only set the study's extent, i.e. which attempts it runs but not what any attempt
computes (the number of attempts: attempt i does not depend on how many there are; the methods:
attempt i of one method does not depend on the others), are named by the caller (``extent``):
they are left out of the stored configuration and ignored in a stored one (older stores kept
``methods``), so a study is extended on the same folder with more attempts or another method.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import pickle
import sqlite3
import tempfile
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from curvitrack.errors import InputError

STORE_NAME = "study.sqlite"
_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS attempts (
    key TEXT PRIMARY KEY,
    config_hash TEXT NOT NULL,
    seed INTEGER NOT NULL,
    method TEXT NOT NULL,
    speed REAL,
    rung TEXT NOT NULL,
    outcome TEXT NOT NULL,
    metrics TEXT NOT NULL,
    log_path TEXT NOT NULL,
    payload BLOB
);
"""


@dataclass(frozen=True)
class Row:
    """What the store keeps of one attempt (the module docstring names the columns)."""

    key: str
    seed: int
    method: str
    speed: float | None
    rung: str
    outcome: str
    metrics: Mapping[str, Any]
    log_path: str
    payload: Any


def config_hash(config: Mapping[str, Any]) -> str:
    """SHA-256 of the configuration's canonical JSON."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(value, Mapping):
        flat: dict[str, Any] = {}
        for name, item in value.items():
            flat.update(_flatten(item, f"{prefix}.{name}" if prefix else str(name)))
        return flat
    return {prefix: value}


def changed_field(stored: Mapping[str, Any], current: Mapping[str, Any]) -> str | None:
    """The first dotted field name whose value differs between two configurations, or None."""
    old, new = _flatten(stored), _flatten(json.loads(json.dumps(current, default=str)))
    for name in sorted(old.keys() | new.keys()):
        before, after = old.get(name, "<absent>"), new.get(name, "<absent>")
        if before != after:
            return f"{name} (stored {before!r}, now {after!r})"
    return None


def remove_store(path: Path) -> None:
    """Delete a store and its WAL files (``--restart``)."""
    for suffix in ("", "-wal", "-shm"):
        with contextlib.suppress(FileNotFoundError):
            Path(f"{path}{suffix}").unlink()


class StudyStore:
    """An open study store (use :func:`open_store`, or :func:`read_store` to only read one)."""

    def __init__(self, path: Path, config: Mapping[str, Any] | None) -> None:
        """Open ``path`` for the study ``config``; ``config=None`` opens an existing store
        read-only (safe beside a study that is writing it: WAL readers do not block it)."""
        self.path = path
        if config is None:
            self.config_hash = ""
            self._db = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
            return
        self.config_hash = config_hash(config)
        self._db = sqlite3.connect(path, timeout=30.0, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")  # WAL: durable except on power loss
        self._db.executescript(_SCHEMA)

    def close(self) -> None:
        self._db.close()

    def done(self) -> set[str]:
        """Keys of the attempts stored with a result (a failed attempt is not done)."""
        rows = self._db.execute("SELECT key FROM attempts WHERE outcome != 'error'")
        return {key for (key,) in rows}

    def done_per_method(self) -> dict[str, int]:
        """Stored attempts with a result per method, in the order the methods were first stored."""
        rows = self._db.execute(
            "SELECT method, count(*) FROM attempts WHERE outcome != 'error' "
            "GROUP BY method ORDER BY min(rowid)"
        )
        return dict(rows.fetchall())

    def put(self, row: Row) -> None:
        """Store one attempt in its own transaction (replacing an earlier failed one)."""
        values = (
            row.key, self.config_hash, row.seed, row.method, row.speed, row.rung, row.outcome,
            json.dumps(row.metrics, sort_keys=True, default=float), row.log_path,
            None if row.payload is None else pickle.dumps(row.payload, protocol=5),
        )  # fmt: skip
        self._db.execute("INSERT OR REPLACE INTO attempts VALUES (?,?,?,?,?,?,?,?,?,?)", values)

    def rows(self, keys: Iterable[str]) -> list[Row]:
        """The stored attempts of ``keys``, in that order (a missing key is an error)."""
        wanted = list(keys)
        found: dict[str, Row] = {}
        query = "SELECT key, seed, method, speed, rung, outcome, metrics, log_path, payload "
        for start in range(0, len(wanted), 500):
            chunk = wanted[start : start + 500]
            marks = ",".join("?" * len(chunk))
            for values in self._db.execute(f"{query} FROM attempts WHERE key IN ({marks})", chunk):
                key, seed, method, speed, rung, outcome, metrics, log_path, payload = values
                found[key] = Row(
                    key, seed, method, speed, rung, outcome, json.loads(metrics), log_path,
                    None if payload is None else pickle.loads(payload),
                )  # fmt: skip
        missing = [k for k in wanted if k not in found]
        if missing:
            raise InputError(f"{self.path}: attempts not in the store: {missing[:3]}")
        return [found[k] for k in wanted]

    def keys_with(self, outcomes: Iterable[str]) -> list[str]:
        """Keys of the stored attempts whose outcome is one of ``outcomes``, sorted."""
        wanted = sorted(set(outcomes))
        marks = ",".join("?" * len(wanted))
        query = f"SELECT key FROM attempts WHERE outcome IN ({marks}) ORDER BY key"
        return [key for (key,) in self._db.execute(query, wanted)]

    def stored_config(self) -> Mapping[str, Any] | None:
        """The configuration of the study stored here (None: an empty store)."""
        row = self._db.execute("SELECT value FROM meta WHERE name = 'config'").fetchone()
        return None if row is None else json.loads(row[0])

    def _claim(self, config: Mapping[str, Any], extent: frozenset[str]) -> None:
        stored = self.stored_config()
        if stored is None:
            text = json.dumps(config, sort_keys=True, default=str)
            self._db.execute("INSERT INTO meta VALUES ('config', ?)", (text,))
            return
        kept = {name: value for name, value in stored.items() if name not in extent}
        changed = changed_field(kept, config)
        if changed is not None:
            raise InputError(
                f"{self.path}: the study stored here has another configuration: {changed}; "
                "give --restart to discard the stored attempts, or another --out"
            )


@contextlib.contextmanager
def open_store(
    folder: str | Path | None,
    config: Mapping[str, Any],
    *,
    restart: bool = False,
    extent: Iterable[str] = (),
) -> Iterator[StudyStore]:
    """Open (create) ``folder/study.sqlite`` for ``config``, whose top-level fields ``extent``
    are not part of the study's identity (module docstring). ``folder=None``: a store in a
    temporary folder, removed afterwards (a study run as a library call without an output
    folder)."""
    ignored = frozenset(extent)
    config = {name: value for name, value in config.items() if name not in ignored}
    if folder is None:
        with tempfile.TemporaryDirectory(prefix="curvitrack-study-") as temporary:
            with open_store(temporary, config) as store:
                yield store
        return
    folder = Path(folder)
    path = folder / STORE_NAME
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if restart:
            remove_store(path)
        store = StudyStore(path, config)
    except (OSError, sqlite3.Error) as error:
        raise InputError(f"{path}: cannot open the study store: {error}") from None
    try:
        store._claim(config, ignored)
        yield store
    finally:
        store.close()


@contextlib.contextmanager
def read_store(folder: str | Path) -> Iterator[tuple[StudyStore, Mapping[str, Any]]]:
    """Open ``folder/study.sqlite`` read-only: (the store, its study's configuration); an
    InputError when there is none, it is empty or it cannot be read (e.g. not SQLite)."""
    path = Path(folder) / STORE_NAME
    if not path.is_file():
        raise InputError(f"{folder}: no study store here ({STORE_NAME}); give a study's --out")
    try:
        store = StudyStore(path, None)
    except sqlite3.Error as error:
        raise InputError(f"{path}: cannot read the study store: {error}") from None
    try:
        try:
            config = store.stored_config()
        except sqlite3.Error as error:
            raise InputError(f"{path}: cannot read the study store: {error}") from None
        if config is None:
            raise InputError(f"{path}: the study store is empty (no study has run here)")
        yield store, config
    finally:
        store.close()
