"""Shared test helpers: machine-speed-independent MPCs, the real-data folder, hypothesis settings.

- :func:`make_mpc` builds landing MPCs with a generous QP time limit: the solvers' iteration limits
  already bound the work, and a test checks what a solve returns, never how fast (the 20 ms
  budget of the default config is measured by ``curvitrack bench mpc``).
- The real logs live outside the repository, in ``shared/realdata`` beside the clone
  (``<repository>/../shared/realdata``), or wherever ``CURVITRACK_REALDATA`` points. A test marked
  ``@pytest.mark.realdata(SUBFOLDER, PATTERN)`` gets each matching file as its ``real_file``
  argument; when none is found it is skipped, or fails when the environment variable ``CI`` is
  set (CI has the data, so a missing folder is a broken checkout, not a reason to pass).
- Hypothesis runs without its per-example deadline and its too-slow health check (both
  wall-clock limits) and derandomized (the same examples on every run); each test keeps its own
  example budget. ``pytest --fuzz N`` is the longer search: N examples per property test of the
  fuzz campaign (tests/test_fuzz_*.py, ``CURVITRACK_FUZZ_EXAMPLES``), randomized (a failure
  prints the seed that reproduces it: ``--hypothesis-seed``).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, settings

#: the repository's root folder (this file is ``<root>/tests/conftest.py``).
REPO_ROOT = Path(__file__).resolve().parent.parent
#: environment variable that overrides the real-data folder.
REALDATA_ENV = "CURVITRACK_REALDATA"
#: QP time limit of the MPCs built by tests [s]: far above any solve on a loaded machine.
TEST_SOLVER_TIME_LIMIT_S = 10.0
pytest_plugins = ["pytester"]  # tests/test_repository.py runs pytest on small test files

settings.register_profile(
    "curvitrack",
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "curvitrack-fuzz", parent=settings.get_profile("curvitrack"), derandomize=False
)
settings.load_profile("curvitrack")
#: what sets the fuzz campaign's example budget (read by tests/test_fuzz_*.py at import)
FUZZ_ENV = "CURVITRACK_FUZZ_EXAMPLES"


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--fuzz",
        type=int,
        default=None,
        metavar="N",
        help="the longer fuzz search: N randomized examples per property test of "
        "tests/test_fuzz_*.py (default: their fixed, derandomized budget)",
    )


def in_ci() -> bool:
    """Whether the tests run in CI (the environment variable ``CI`` is set and not false)."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def realdata_root() -> Path:
    """The real-data folder: ``$CURVITRACK_REALDATA``, else ``<repository>/../shared/realdata``."""
    override = os.environ.get(REALDATA_ENV, "").strip()
    return Path(override) if override else REPO_ROOT.parent / "shared" / "realdata"


def realdata_files(subfolder: str, pattern: str) -> list[Path]:
    """The real-data files ``<root>/<subfolder>/<pattern>``, sorted (empty when absent)."""
    folder = realdata_root() / subfolder
    return sorted(path for path in folder.glob(pattern) if path.is_file())


def pytest_configure(config: pytest.Config) -> None:
    examples = config.getoption("--fuzz")
    if examples is not None:
        if examples < 1:
            raise pytest.UsageError(f"--fuzz must be >= 1, got {examples}")
        os.environ[FUZZ_ENV] = str(examples)  # before the fuzz modules are imported
        settings.load_profile("curvitrack-fuzz")
    config.addinivalue_line(
        "markers",
        "realdata(subfolder, pattern): parametrize the argument real_file over the real-data "
        "files; skip when absent (fail in CI)",
    )


class _MissingRealData:
    """Parameter of a real-data test whose files were not found."""

    def __init__(self, where: Path, pattern: str) -> None:
        self.message = f"no real data {pattern} in {where} (set {REALDATA_ENV} to its folder)"


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """Parametrize ``real_file`` of the tests marked ``realdata`` over the matching files."""
    marker = metafunc.definition.get_closest_marker("realdata")
    if marker is None:
        return
    subfolder, pattern = marker.args
    files: list[Any] = realdata_files(subfolder, pattern)
    ids = [path.name for path in files]
    if not files:
        files, ids = [_MissingRealData(realdata_root() / subfolder, pattern)], ["missing"]
    metafunc.parametrize("real_file", files, ids=ids, indirect=True)


@pytest.fixture
def real_file(request: pytest.FixtureRequest) -> Path:
    """One real-data file of a ``realdata`` test; skips (fails in CI) when there is none."""
    value = request.param
    if isinstance(value, _MissingRealData):
        if in_ci():
            pytest.fail(f"CI: {value.message}")
        pytest.skip(value.message)
    return value


@pytest.fixture(scope="session")
def make_mpc() -> Callable[..., Any]:
    """``make_mpc(**fields)``: a LandingMPC of ``MPCConfig(**fields)`` with a generous time limit
    (unless the test sets ``solver_time_limit_s`` itself)."""
    from curvitrack.control import LandingMPC, MPCConfig

    def build(**fields: Any) -> LandingMPC:
        fields.setdefault("solver_time_limit_s", TEST_SOLVER_TIME_LIMIT_S)
        return LandingMPC(MPCConfig(**fields))

    return build
