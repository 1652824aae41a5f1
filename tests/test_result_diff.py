"""``study compare``: two study outputs, number by number."""

from __future__ import annotations

import json
import math

import pytest
from click.testing import CliRunner

from curvitrack.cli import cli
from curvitrack.errors import InputError
from curvitrack.studies.result_diff import all_equal, compare_outputs, json_differences


def _write(folder, name, payload):
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(payload, indent=2))


def test_values_are_compared_exactly_key_by_key():
    base = {
        "config": {"speed": 3.0},
        "curvitrack": {"median": 0.05, "counts": [20, 0], "n": math.nan},
    }
    same = {
        "config": {"chase": {"speed": 3.0}},
        "curvitrack": {"median": 0.05, "counts": [20, 0], "n": math.nan},
        "wall_s": 9.0,
    }
    assert json_differences(base, same) == []
    changed = {**same, "curvitrack": {"median": 0.050000001, "counts": [19, 1], "n": math.nan}}
    assert json_differences(base, changed) == [
        "/curvitrack/counts[0]: 20 vs 19", "/curvitrack/counts[1]: 0 vs 1",
        "/curvitrack/median: 0.05 vs 0.050000001",
    ]  # fmt: skip
    assert json_differences(base, same, ignored=()) == [
        "/config/chase: only in new", "/config/speed: only in base",
    ]  # fmt: skip
    assert json_differences({"a": [1, 2]}, {"a": [1]}) == ["/a: 2 vs 1 entries"]
    assert json_differences({"a": 1}, {"a": "1"}) == ["/a: 1 vs '1'"]
    assert json_differences({"a": 1}, {"a": 1.0}) == []


def test_two_folders_are_compared_file_by_file(tmp_path):
    base, new = tmp_path / "base", tmp_path / "new"
    _write(base, "a/results.json", {"x": 1.5})
    _write(new, "a/results.json", {"x": 1.5})
    _write(base, "b.json", {"config": 1, "x": [1, 2]})
    _write(new, "b.json", {"config": 2, "x": [1, 2]})
    _write(base, "c.json", {"x": 1})
    _write(new, "c.json", {"x": 2})
    _write(base, "gone.json", {})
    _write(new, "added.json", {})
    status = {str(r.path): r.status for r in compare_outputs(base, new)}
    assert status == {
        "a/results.json": "byte-identical", "b.json": "equal", "c.json": "different",
        "gone.json": "only in base", "added.json": "only in new",
    }  # fmt: skip
    assert not all_equal(compare_outputs(base, new))
    result = CliRunner().invoke(cli, ["study", "compare", str(base), str(new)])
    assert (
        result.exit_code == 1 and "`c.json`:" in result.output and "- /x: 1 vs 2" in result.output
    )
    for name in ("c.json", "gone.json", "added.json"):
        (base / name).unlink(missing_ok=True)
        (new / name).unlink(missing_ok=True)
    result = CliRunner().invoke(cli, ["study", "compare", str(base), str(new), "--json"])
    assert result.exit_code == 0
    assert json.loads(result.output)["b.json"] == {"status": "equal", "differences": []}


def test_bad_folders_are_errors_naming_them(tmp_path):
    with pytest.raises(InputError, match="not a folder"):
        compare_outputs(tmp_path / "missing", tmp_path)
    with pytest.raises(InputError, match="no JSON file"):
        compare_outputs(tmp_path, tmp_path)
    (tmp_path / "bad.json").write_text("{")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "bad.json").write_text("[]")
    with pytest.raises(InputError, match=r"bad\.json: not a readable JSON file"):
        compare_outputs(tmp_path, tmp_path / "other")
