"""The project's one compiler switch: :func:`compiled`, numba's ``njit`` with an on-disk cache.

The per-step arithmetic of the simulator (the quadrotor plant and its inner loop, stepped 200
times per simulated second) and of the predictors' forecasts is plain float arithmetic in
loops: compiled, it costs a small fraction of what the interpreter takes for the same lines
(docs/simulator.md, "Speed"). The compiled functions are ordinary Python functions on floats
and float64 arrays; ``NUMBA_DISABLE_JIT=1`` runs them in the interpreter (for a debugger or a
coverage tool), with the same results.

Options, one place for the whole project:

- ``cache=True``: the machine code is stored beside the module (``__pycache__``) or, where
  that folder cannot be written, in numba's user cache (``NUMBA_CACHE_DIR``), so only the first
  process on a machine compiles (a few seconds); study workers reuse it.
- ``error_model="numpy"``: a division by zero gives inf or NaN instead of raising; the callers
  check their outputs for finiteness and raise :class:`~curvitrack.errors.InputError` there.
- no ``fastmath``: IEEE arithmetic in the order written, so compiled and interpreted runs agree
  to rounding.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeVar, cast

import numba
import numpy as np
from numpy.typing import NDArray

F = TypeVar("F", bound=Callable[..., Any])


def compiled(function: F) -> F:
    """``function`` compiled to machine code at its first call (module docstring)."""
    return cast(F, numba.njit(cache=True, error_model="numpy")(function))


def record_array(rows: Sequence[tuple[Any, ...]], dtype: np.dtype[np.void]) -> NDArray[np.void]:
    """A structured array for compiled code that reads its fields by name (``row.mass``).

    Compiled, a plain structured array (numba checks its type at a call in well under a
    microsecond; a recarray or a tuple of many fields takes several); interpreted
    (``NUMBA_DISABLE_JIT=1``), a recarray, whose rows have the same attribute access.
    """
    array = np.array(list(rows), dtype=dtype)
    interpreted = bool(getattr(numba.config, "DISABLE_JIT", False))  # set from the environment
    return array.view(np.recarray) if interpreted else array
