"""Predictors from other packages (the ``curvitrack.predictors`` entry-point group): a real
installed distribution (a ``.dist-info`` folder on the path, what pip writes), found by
importlib.metadata in fresh processes, the Dask workers of a study among them."""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from curvitrack.io.poselog import PoseLog, write_pose_log
from curvitrack.prediction.base import Predictor
from curvitrack.prediction.config import FilterConfig, Lkf12Config
from curvitrack.prediction.lkf12 import Lkf12
from curvitrack.prediction.registry import BUILT_IN, METHODS, _entry

PLUGIN = '''
from curvitrack.prediction.config import Lkf12Config
from curvitrack.prediction.lkf12 import Lkf12


class AprilTagLkfConfig(Lkf12Config):
    """The 12D LKF on the AprilTag poses alone, its velocity noise doubled."""

    sensors: tuple[str, ...] = ("apriltag",)
    velocity_noise: float = 0.5


class AprilTagLkf(Lkf12):
    method = "apriltag_lkf"
    config_class = AprilTagLkfConfig

    def __init__(self, config=None):
        super().__init__(config or AprilTagLkfConfig())


def not_a_predictor():
    return None
'''

ENTRY_POINTS = """
[curvitrack.predictors]
apriltag_lkf = example_plugin:AprilTagLkf
lkf12 = example_plugin:AprilTagLkf
missing = example_plugin_that_is_not_installed:Predictor
function = example_plugin:not_a_predictor
"""


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory) -> Path:
    """A folder holding the plugin package and its distribution metadata, as pip installs it."""
    root = tmp_path_factory.mktemp("site")
    (root / "example_plugin").mkdir()
    (root / "example_plugin" / "__init__.py").write_text(PLUGIN)
    info = root / "example_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: example-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(ENTRY_POINTS)
    return root


def _run(plugin_path: Path, *argv: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    path = os.pathsep.join(filter(None, [str(plugin_path), os.environ.get("PYTHONPATH")]))
    env = os.environ | {"PYTHONPATH": path, "PYTHONWARNINGS": "default"}
    return subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True, timeout=600)


def test_an_installed_plugin_is_a_method_and_broken_ones_are_skipped_with_a_reason(
    plugin_path, tmp_path
):
    code = "from curvitrack.prediction.registry import METHODS; print(','.join(METHODS))"
    done = _run(plugin_path, sys.executable, "-c", code, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "curvitrack,lkf12,ukf3d,apriltag_lkf"
    assert "'lkf12' (example_plugin:AprilTagLkf) skipped: the name is taken" in done.stderr
    assert "'missing' (example_plugin_that_is_not_installed:Predictor) skipped" in done.stderr
    assert "ModuleNotFoundError" in done.stderr
    assert "'function' (example_plugin:not_a_predictor) skipped" in done.stderr
    assert "is not a subclass of curvitrack's Predictor" in done.stderr


def test_the_commands_and_a_study_on_dask_workers_take_the_plugin_by_name(plugin_path, tmp_path):
    t = np.arange(60) / 10.0
    log = write_pose_log(tmp_path / "log.csv", PoseLog(t=t, x=t, y=0 * t, z=0 * t, heading=0 * t))
    curvitrack = [sys.executable, "-m", "curvitrack"]
    predict = [*curvitrack, "predict", str(log), "--method", "apriltag_lkf", "--horizons", "1"]
    done = _run(plugin_path, *predict, "--out", "pred.csv", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    rows = (tmp_path / "pred.csv").read_text().splitlines()
    assert len(rows) == 1 + 60 and rows[0].startswith("t,horizon,x,y")
    # a straight 1 m/s track: the LKF's 1 s forecast of the last row is ~1 m ahead of it
    last = dict(zip(rows[0].split(","), map(float, rows[-1].split(",")), strict=True))
    assert last["x"] == pytest.approx(t[-1] + 1.0, abs=0.05)

    (tmp_path / "study.toml").write_text('methods = ["apriltag_lkf"]\n')
    study = [*curvitrack, "study", "chase", "--config", "study.toml", "--attempts", "2"]
    study += ["--workers", "2", "--no-progress", "--out", "out"]
    done = _run(plugin_path, *study, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    with sqlite3.connect(tmp_path / "out" / "study.sqlite") as db:
        rows = db.execute("SELECT method, outcome FROM attempts ORDER BY key").fetchall()
    assert [method for method, _ in rows] == ["apriltag_lkf", "apriltag_lkf"]
    assert all(outcome != "error" for _, outcome in rows)  # both ran on the Dask workers
    assert "apriltag_lkf" in (tmp_path / "out" / "table.md").read_text()


class _Abstract(Predictor[Lkf12Config]):  # implements none of the abstract methods
    method = "abstract"
    config_class = Lkf12Config


class _NoDefaults(FilterConfig):
    pass  # FilterConfig.sensors has no default


def test_the_plugin_rules_name_what_is_wrong():
    class Renamed(Lkf12):
        method = "renamed"

    class BadConfig(Lkf12):
        method = "bad_config"
        config_class = dict  # type: ignore[assignment]

    class NoDefaults(Lkf12):
        method = "no_defaults"
        config_class = _NoDefaults

    with pytest.raises(ValueError, match=r"Renamed.method is 'renamed', .* name is 'other'"):
        _entry(Renamed, "other")
    with pytest.raises(ValueError, match="config_class must be a FilterConfig subclass"):
        _entry(BadConfig, "bad_config")
    with pytest.raises(ValueError, match="sensors"):
        _entry(NoDefaults, "no_defaults")
    with pytest.raises(ValueError, match=r"does not implement .*_forecast"):
        _entry(_Abstract, "abstract")
    assert BUILT_IN == ("curvitrack", "lkf12", "ukf3d")
    assert all(METHODS[name] == _entry(METHODS[name][0], name) for name in BUILT_IN)


def test_the_plugin_documentation_example_is_this_test_plugin():
    """docs/prediction.md shows the plugin this test installs (the same classes)."""
    docs = (Path(__file__).resolve().parents[1] / "docs" / "prediction.md").read_text()
    assert textwrap.dedent(PLUGIN.split("\n\ndef not_a_predictor")[0]).strip() in docs
    assert 'apriltag_lkf = "example_plugin:AprilTagLkf"' in docs
