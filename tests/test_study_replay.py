"""``curvitrack study replay``: a stored chase / safety attempt flown again from its study store
(real SQLite stores written by real tiny studies), and the campaign report's failure list."""

from __future__ import annotations

import dataclasses
import json
import shutil
import sqlite3
from pathlib import Path

import pytest

from curvitrack.cli import main
from curvitrack.studies.chase_study import attempt_key
from curvitrack.studies.replay import replay_attempt, study_config
from curvitrack.studies.safety import SafetyConfig, method_safety, run_safety, safety_markdown
from curvitrack.studies.store import STORE_NAME, Row, open_store

TINY = 'methods = ["curvitrack"]\nlanding_window = [16.0, 16.0]\nlanding_budget = 4.0\n'


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """A tiny chase study's output folder (one attempt, CurviTrack)."""
    folder = tmp_path_factory.mktemp("replay")
    config = folder / "tiny.toml"
    config.write_text(TINY)
    args = ["study", "chase", "--attempts", "1", "--workers", "1", "--config", str(config)]
    assert main([*args, "--no-progress", "--out", str(folder / "out")]) == 0
    return folder / "out"


def test_a_stored_attempt_flies_again_exactly_with_its_log(study, tmp_path, capsys):
    key = attempt_key(3.0, 0, "curvitrack")  # the chase study's default speed
    log = tmp_path / "log"
    assert main(["study", "replay", "--out", str(study), "--key", key, "--log", str(log)]) == 0
    shown = capsys.readouterr().out
    assert f"# Attempt {key}" in shown and "reproduced exactly" in shown
    stored = json.loads((study / "results.json").read_text())["curvitrack"]
    replay = replay_attempt(study, key)
    assert replay.exact and replay.record.outcome == replay.stored.outcome
    assert stored["landings"]["attempts"] == 1
    ticks = (log / "ticks.csv").read_text().splitlines()
    assert ticks[0].startswith("t,uav_x,uav_y,uav_z,deck_x") and len(ticks) == len(replay.run.t) + 1
    timeline = (log / "replay.md").read_text()
    assert "landing_started" in timeline and "Contact at" in timeline
    assert (log / "replay.png").read_bytes()[:4] == b"\x89PNG"
    # --attempt / --method name the same attempt; the default log folder is OUT/replay/KEY
    assert main(["study", "replay", "--out", str(study), "--attempt", "0", "--method",
                 "curvitrack"]) == 0  # fmt: skip
    assert (study / "replay" / key.replace("/", "-") / "replay.md").is_file()


def test_without_a_key_the_crashes_and_misses_are_listed_with_their_commands(study, tmp_path,
                                                                              capsys):  # fmt: skip
    copy = tmp_path / "copy"
    shutil.copytree(study, copy)
    assert main(["study", "replay", "--out", str(copy)]) == 0
    assert capsys.readouterr().out.startswith("0 attempts crashed or missed")
    with sqlite3.connect(copy / STORE_NAME) as db:
        db.execute("UPDATE attempts SET outcome = 'crashed'")
    assert main(["study", "replay", "--out", str(copy)]) == 0
    shown = capsys.readouterr().out
    assert shown.startswith("1 attempts crashed or missed")
    assert f"curvitrack study replay --out {copy} --key 3ms/0000000/curvitrack" in shown
    # flown again, it lands: the stored outcome is not reproduced, and the exit code says so
    assert main(["study", "replay", "--out", str(copy), "--key", "3ms/0000000/curvitrack"]) == 1
    assert "NOT reproduced: stored 'crashed'" in capsys.readouterr().out


def _replay_error(capsys, *options: str) -> str:
    assert main(["study", "replay", *options]) == 2
    return capsys.readouterr().err


def test_bad_replays_are_one_line_errors(study, tmp_path, capsys):
    assert "no study store here" in _replay_error(capsys, "--out", str(tmp_path))
    assert "no finished attempt '3ms/0000009/curvitrack'" in _replay_error(
        capsys, "--out", str(study), "--key", "3ms/0000009/curvitrack"
    )
    assert "go together" in _replay_error(capsys, "--out", str(study), "--attempt", "0")
    assert "not both" in _replay_error(
        capsys, "--out", str(study), "--key", "k", "--attempt", "0", "--method", "lkf12"
    )
    assert "must be >= 0" in _replay_error(
        capsys, "--out", str(study), "--attempt", "-1", "--method", "lkf12"
    )
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / STORE_NAME).write_bytes(b"not a database at all, just bytes" * 100)
    assert "cannot read the study store" in _replay_error(capsys, "--out", str(broken))
    # a store of another kind of study
    other = tmp_path / "other"
    with open_store(other, {"horizons": [1.0]}) as store:
        store.put(Row("a", 0, "lkf12", None, "calm", "done", {"error": 0.1}, "", None))
    assert "not a chase or safety study" in _replay_error(capsys, "--out", str(other), "--key", "a")


def test_a_store_of_another_version_names_the_fields_that_differ(study, tmp_path, capsys):
    copy = tmp_path / "old"
    shutil.copytree(study, copy)
    with sqlite3.connect(copy / STORE_NAME) as db:
        (text,) = db.execute("SELECT value FROM meta WHERE name = 'config'").fetchone()
        config = json.loads(text)
        config["wind_shear"] = 0.1  # a field this version does not have
        del config["landing_budget"]
        db.execute("UPDATE meta SET value = ? WHERE name = 'config'", (json.dumps(config),))
    error = _replay_error(capsys, "--out", str(copy), "--key", "3ms/0000000/curvitrack")
    assert "ChaseStudyConfig of another curvitrack version" in error
    assert "missing fields ['landing_budget']" in error and "unknown fields ['wind_shear']" in error


def test_a_safety_store_replays_as_a_safety_campaign():
    fields = SafetyConfig().model_dump(mode="json")
    del fields["attempts"]
    config = study_config(fields, 41, "test")
    assert isinstance(config, SafetyConfig) and config.attempts == 42


def test_the_safety_report_lists_what_crashed_with_the_replay_command(tmp_path):
    config = SafetyConfig(
        attempts=1, methods=("curvitrack",), landing_window=(16.0, 16.0), landing_budget=4.0
    )
    result = run_safety(config, out=tmp_path / "campaign", workers=1, progress=False)
    assert "No attempt crashed or missed the deck." in safety_markdown(result, tmp_path)
    (record,) = result.study.records["curvitrack"]
    crashed = dataclasses.replace(record, outcome="crashed", contact_offset=2.5)
    study = dataclasses.replace(result.study, records={"curvitrack": [crashed]})
    methods = {"curvitrack": method_safety("curvitrack", [crashed], config.confidence)}
    text = safety_markdown(dataclasses.replace(result, study=study, methods=methods), "C")
    assert "| curvitrack | 0 | crashed | 2.50 | 16.00 " in text
    assert "`curvitrack study replay --out C --key 4ms/0000000/curvitrack`" in text
