"""The study engine: every study's attempts run as Dask distributed tasks, results go to the store.

One :class:`Engine` per command:

- ``workers=1`` (no ``scheduler``) runs the attempts in this process, one after the other;
- ``workers=N`` starts a :class:`distributed.LocalCluster` of N single-threaded worker processes
  (default N: the core count) when the first attempt has to run;
- ``scheduler="tcp://HOST:PORT"`` joins a running cluster (``dask scheduler`` / ``dask worker``,
  or dask-jobqueue / dask-kubernetes; docs/studies.md).

:meth:`Engine.run` skips the attempts already in the :class:`~curvitrack.studies.store.
StudyStore`, submits the others, and stores each result as it arrives (in the client: a worker
never writes the store). A worker that dies is replaced and its task rerun by Dask. The results
come back from the store in the order of the attempts given, so a study's tables do not depend on
the worker count, the completion order or on how often it was resumed. Each attempt carries its
own seed: it computes the same result wherever it runs, and every worker is checked to run the
client's code (:mod:`curvitrack.studies.worker_code`).

Ctrl-C (SIGINT) while a cluster runs sets a flag that the result loop checks every 0.2 s: it
then cancels the queued tasks and closes the cluster (ending the running ones) before raising
:class:`KeyboardInterrupt`, so the command exits at once (a Ctrl-C raised inside the client's
machinery could leave its threads waiting).
"""

from __future__ import annotations

import logging
import os
import re
import signal
import threading
import time
import traceback
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from curvitrack.errors import AttemptsFailed, InputError
from curvitrack.studies.store import Row, StudyStore
from curvitrack.studies.worker_code import (
    check_workers_code,
    checked_task,
    code_identity,
    mismatch_error,
)

#: result -> (outcome, metrics as JSON-able dict): what the store's columns show of a payload.
Describe = Callable[[Any], tuple[str, dict]]


@dataclass(frozen=True)
class Attempt:
    """One unit of work: ``function(*args)`` (``function(shared, *args)`` when the run has
    shared data) returns the payload stored under ``key``; the other fields fill the store's
    columns (``seed``: the attempt's own seed; ``speed`` [m/s]; ``rung``: sea state or rung).
    ``cost`` is the attempt's expected run time in any unit common to one run (e.g. simulated
    seconds): a cluster starts the costliest of each block first (:func:`submission_order`)."""

    key: str
    function: Callable[..., Any]
    args: tuple
    seed: int
    method: str = ""
    speed: float | None = None
    rung: str = ""
    cost: float = 1.0


@contextmanager
def sigint_as_flag() -> Iterator[threading.Event]:
    """Ctrl-C sets a flag instead of raising wherever the main thread is (the module docstring);
    the caller checks it at safe points."""
    flag = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return
    previous = signal.signal(signal.SIGINT, lambda *_: flag.set())
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)


def check_workers(workers: int | None, scheduler: str | None) -> None:
    """``--workers`` must be >= 1 and ``--scheduler`` a ``tcp://HOST:PORT``-style address whose
    scheme is one of Dask's communication backends (tcp, tls, ws, ...)."""
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be >= 1, got {workers}")
    if scheduler is None:
        return
    if not re.fullmatch(r"[a-z+]+://\S+", scheduler):
        raise InputError(f"--scheduler: need an address like tcp://HOST:PORT, got {scheduler!r}")
    from distributed.comm.registry import backends

    scheme = scheduler.split("://", 1)[0]
    if scheme not in backends:
        raise InputError(
            f"--scheduler: unknown address scheme {scheme!r} in {scheduler!r}; Dask knows "
            f"{', '.join(sorted(backends))} (e.g. tcp://HOST:PORT)"
        )


class Engine:
    """Where a command's attempts run (module docstring); use as a context manager."""

    def __init__(self, workers: int | None = None, scheduler: str | None = None) -> None:
        check_workers(workers, scheduler)
        self.workers = workers if workers is not None else (os.cpu_count() or 1)
        self.scheduler = scheduler
        self._client: Any = None
        self._cluster: Any = None
        self._shared: tuple[Any, tuple] = (None, ())  # the last shared data and its future

    def _scatter(self, client: Any, shared: Any) -> tuple:
        """``shared`` on every worker (once while it is the same object), as task arguments."""
        if shared is None:
            return ()
        if self._shared[0] is not shared:  # in a list: scatter sends a tuple's items one by one
            self._shared = (shared, tuple(client.scatter([shared], broadcast=True)))
        return self._shared[1]

    @property
    def in_process(self) -> bool:
        """Attempts run in this process (``--workers 1``, no scheduler)."""
        return self.scheduler is None and self.workers == 1

    def __enter__(self) -> Engine:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    def close(self, timeout: float | None = None) -> None:
        """Close the client and the local cluster (ends its worker processes).

        Shutting down only ends processes: every result is stored by then. So a shutdown slower
        than ``timeout`` [s] (default :data:`CLOSE_TIMEOUT_S`; worker processes that take long
        to exit on a loaded machine, Dask then kills them) is a warning, not an error that would
        end a finished study before its tables are written."""
        timeout = CLOSE_TIMEOUT_S if timeout is None else timeout
        client, cluster, self._client, self._cluster = self._client, self._cluster, None, None
        self._shared = (None, ())
        for name, part in (("client", client), ("local cluster", cluster)):
            if part is None:
                continue
            try:
                part.close(timeout=timeout)
            except TimeoutError:
                logging.getLogger(__name__).warning(
                    "the Dask %s took longer than %g s to close", name, timeout
                )

    def client(self) -> Any:
        """The Dask client, starting the local cluster or joining the scheduler on first use."""
        if self._client is None:
            from distributed import Client, LocalCluster

            if self.scheduler is not None:
                self._client = Client(self.scheduler, timeout=30)
            else:
                self._cluster = LocalCluster(
                    n_workers=self.workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",  # any free port: never "8787 in use"
                    silence_logs=logging.ERROR,
                )
                self._client = Client(self._cluster)
        return self._client

    def run(
        self,
        attempts: Sequence[Attempt],
        store: StudyStore,
        describe: Describe,
        *,
        desc: str = "attempts",
        progress: bool = True,
        shared: Any = None,
        tally: Sequence[str] = (),
    ) -> list[Any]:
        """Run the attempts not yet in ``store``, store each result, return all payloads in the
        order of ``attempts``. ``shared`` (e.g. simulated cases) is sent to every worker once
        and passed as the first argument. The progress bar counts the attempts of this run that
        raised (``failures``) and the attempts, stored ones included, whose outcome is one of
        ``tally`` (e.g. a chase's crashes). Raises :class:`AttemptsFailed` after the others are
        stored if any attempt raised."""
        from tqdm import tqdm

        keys = [a.key for a in attempts]
        if len(set(keys)) != len(keys):
            raise ValueError(f"attempt keys repeat in {desc}")
        done = store.done()
        todo = [a for a in attempts if a.key not in done]
        failed: list[str] = []
        bar = tqdm(
            total=len(attempts),
            initial=len(attempts) - len(todo),
            desc=desc,
            unit="attempt",
            disable=not progress,
        )
        wanted = set(keys)  # the stored attempts count too
        counted = {
            outcome: len(wanted.intersection(store.keys_with([outcome]))) for outcome in tally
        }

        def show_counts() -> None:
            bar.set_postfix({"failures": len(failed), **counted})

        show_counts()

        def finish(attempt: Attempt, payload: Any, error: BaseException | None) -> None:
            if error is None:
                outcome, metrics = describe(payload)
                store.put(_row(attempt, outcome, metrics, "", payload))
                if outcome in counted:
                    counted[outcome] += 1
                    show_counts()
            else:
                log = _write_log(store, attempt, error)
                store.put(_row(attempt, "error", {"error": repr(error)}, log, None))
                failed.append(log)
                show_counts()
            bar.update(1)

        try:
            if self.in_process or not todo:
                for attempt in todo:
                    args = attempt.args if shared is None else (shared, *attempt.args)
                    try:
                        payload = attempt.function(*args)
                    except Exception as error:
                        finish(attempt, None, error)
                    else:
                        finish(attempt, payload, None)
            else:
                self._run_distributed(todo, shared, finish)
        finally:
            bar.close()
        if failed:
            raise AttemptsFailed(
                f"{len(failed)} of {len(attempts)} attempts of {desc} failed (stored; rerun to "
                f"retry them); first traceback: {failed[0]}"
            )
        return [row.payload for row in store.rows(keys)]

    def _run_distributed(
        self,
        todo: Sequence[Attempt],
        shared: Any,
        finish: Callable[[Attempt, Any, BaseException | None], None],
    ) -> None:
        from distributed import as_completed

        pending: dict[Any, Attempt] = {}
        resubmits: Counter[str] = Counter()
        todo = submission_order(todo)
        try:
            with sigint_as_flag() as interrupted:  # from the start: Ctrl-C while workers start
                client = self.client()
                if interrupted.is_set():
                    raise KeyboardInterrupt
                identity = code_identity()
                check_workers_code(client, identity)  # the workers there now; tasks check again
                task = checked_task(identity)
                head = self._scatter(client, shared)
                futures = client.map(  # one graph update; Dask runs them in this order
                    task,
                    [a.function for a in todo],
                    [a.args for a in todo],
                    head=head,
                    pure=False,
                )
                pending.update(zip(futures, todo, strict=True))
                arrivals = as_completed(futures)  # event driven: no per-poll work per future
                while pending:
                    if interrupted.is_set():
                        raise KeyboardInterrupt
                    ready = arrivals.next_batch(block=False)
                    if not ready:
                        time.sleep(POLL_INTERVAL_S)
                        continue
                    for future in ready:
                        attempt = pending.pop(future)
                        if future.status == "cancelled" and resubmits[attempt.key] < RESUBMITS:
                            # the cluster lost it (e.g. a client or scheduler paused past its
                            # timeouts): submit it again; it computes the same result
                            resubmits[attempt.key] += 1
                            again = client.submit(
                                task, attempt.function, attempt.args, head=head, pure=False
                            )
                            pending[again] = attempt
                            arrivals.add(again)
                        elif future.status in ("error", "cancelled"):
                            error = _task_error(future)
                            if mismatch_error(error):  # not the attempt's fault: end the study
                                raise InputError(f"{error}; install the same code on every worker")
                            finish(attempt, None, error)
                        else:
                            finish(attempt, future.result(), None)
                        future.release()
        except BaseException:  # Ctrl-C or a broken client: end now, not after every queued one
            if self._client is not None and pending:
                self._client.cancel(list(pending), force=True)
            self.close(INTERRUPTED_CLOSE_TIMEOUT_S)
            raise


#: how long the client waits before looking for arrived results again [s] (and for Ctrl-C):
#: short against an attempt (~0.1-1 s), so the last results of a run are not left waiting
POLL_INTERVAL_S = 0.02
#: how often a task the cluster cancelled (lost) is submitted again before its attempt fails
RESUBMITS = 3
#: seconds the Dask client and local cluster get to close (Dask's own default, 5 s, was
#: exceeded by worker processes exiting on this 2-core machine at a load of 10)
CLOSE_TIMEOUT_S = 60.0
#: the same after Ctrl-C or a broken client: the user is waiting to get out
INTERRUPTED_CLOSE_TIMEOUT_S = 5.0
#: attempts reordered together by :func:`submission_order`
ORDER_BLOCK = 64


def submission_order(todo: Sequence[Attempt], block: int = ORDER_BLOCK) -> list[Attempt]:
    """The attempts in blocks of ``block`` in their given order, each block costliest first
    (equal costs in their given order). Dask runs the tasks of one submission first in, first
    out (its scheduling policy): within the last block the long attempts start early, so no
    worker is left with one while the others idle; and an interrupted study has stored a prefix
    of the attempts plus at most a block, so its first attempts can be reported while it runs."""
    ranked = sorted(enumerate(todo), key=lambda item: (item[0] // block, -item[1].cost))
    return [attempt for _, attempt in ranked]


@contextmanager
def engine_for(
    engine: Engine | None, workers: int | None = None, scheduler: str | None = None
) -> Iterator[Engine]:
    """``engine`` itself, or a new one for ``workers`` / ``scheduler`` closed afterwards."""
    if engine is not None:
        yield engine
        return
    with Engine(workers, scheduler) as own:
        yield own


def _task_error(future: Any) -> BaseException:
    """The exception of a task that raised, or why the cluster gave up on a cancelled one."""
    if future.status == "cancelled":
        return RuntimeError(f"the cluster cancelled the task {RESUBMITS + 1} times")
    return future.exception()


def _row(attempt: Attempt, outcome: str, metrics: dict, log: str, payload: Any) -> Row:
    return Row(
        attempt.key, attempt.seed, attempt.method, attempt.speed, attempt.rung, outcome, metrics,
        log, payload,
    )  # fmt: skip


def _write_log(store: StudyStore, attempt: Attempt, error: BaseException) -> str:
    """The failed attempt's traceback in ``OUT/logs/<key>.log``; returns its path."""
    from curvitrack.io.files import write_text

    name = re.sub(r"[^A-Za-z0-9_.-]+", "_", attempt.key)
    text = "".join(traceback.format_exception(type(error), error, error.__traceback__))
    return str(write_text(store.path.parent / "logs" / f"{name}.log", text))
