"""Which code a process computes attempts with, so a study never mixes results of two versions.

The study engine's promise, the same results for any worker count and order, holds only when
every worker runs the client's code: on a cluster whose workers were installed at another time
(an older checkout on one node, another numpy on another), attempts would differ silently. A
process's *code identity* (:func:`code_identity`) is a SHA-256 of curvitrack's installed Python
files (paths and contents: the same code installed elsewhere has the same identity), with the
Python version and the versions of the numerical packages the results depend on.

The engine compares each worker's identity with its own before the first attempt and again in
every task (a worker may join later, e.g. a batch job that starts after the study). Both checks
are sent to the workers by value (cloudpickle pickles a function that cannot be imported by its
name with its code), so they run on a worker with any curvitrack version, or none; a mismatch
ends the study with an error naming the worker and both identities (docs/studies.md).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

#: the installed distributions besides curvitrack whose versions the numbers depend on
NUMERICAL_PACKAGES = ("numpy", "scipy", "daqp", "pyqpmad", "osqp")
#: the start of the error a task raises on a worker whose code differs from the client's
MISMATCH = "curvitrack study worker runs other code"


def identity_probe() -> Callable[[], str]:
    """A function (picklable by value, standard library only) that returns the calling
    process's code identity (module docstring)."""
    packages = NUMERICAL_PACKAGES

    def probe() -> str:
        import hashlib
        import importlib.util
        import sys
        from importlib import metadata
        from pathlib import Path

        spec = importlib.util.find_spec("curvitrack")
        if spec is None or not spec.submodule_search_locations:
            return "no curvitrack installed"
        root = Path(next(iter(spec.submodule_search_locations)))
        digest = hashlib.sha256()
        for path in sorted(root.rglob("*.py")):  # not an editor's swap or backup file
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(path.read_bytes())
        versions = []
        for name in packages:
            try:
                versions.append(f"{name} {metadata.version(name)}")
            except metadata.PackageNotFoundError:
                versions.append(f"{name} none")
        return (
            f"curvitrack files {digest.hexdigest()[:16]}, python {sys.version.split()[0]}, "
            + ", ".join(versions)
        )

    return probe


def code_identity() -> str:
    """This process's code identity (module docstring)."""
    return identity_probe()()


def checked_task(expected: str) -> Callable[..., Any]:
    """The engine's task, by value: ``function(*head, *args)`` on a worker whose code identity
    (computed once per worker) is ``expected``; otherwise a RuntimeError starting with
    :data:`MISMATCH` that names the worker and both identities."""
    probe, mismatch = identity_probe(), MISMATCH

    def task(function: Callable[..., Any], args: tuple, head: tuple = ()) -> Any:
        from distributed import get_worker

        worker = get_worker()
        cache = vars(worker)  # once per worker process
        found = cache.get("curvitrack_code_identity") or probe()
        cache["curvitrack_code_identity"] = found
        if found != expected:
            raise RuntimeError(
                f"{mismatch}: worker {worker.address} has {found}; the client has {expected}"
            )
        return function(*head, *args)

    return task


def check_workers_code(client: Any, expected: str) -> None:
    """Compare the code identity of every worker the Dask ``client`` sees now with
    ``expected`` (the client's); an InputError names the workers that differ."""
    from curvitrack.errors import InputError

    found = client.run(identity_probe())
    different = {address: code for address, code in found.items() if code != expected}
    if different:
        listed = "; ".join(f"{address}: {code}" for address, code in sorted(different.items()))
        raise InputError(
            f"{len(different)} of {len(found)} workers run other code than this client "
            f"({expected}): {listed}. Install the same curvitrack (and numerical packages) on "
            "every worker, or start them from the client's environment"
        )


def mismatch_error(error: BaseException) -> bool:
    """Whether a task's error is a worker's code mismatch (:func:`checked_task`)."""
    return isinstance(error, RuntimeError) and str(error).startswith(MISMATCH)
