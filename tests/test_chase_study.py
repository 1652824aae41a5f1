"""The chase study: outcome rules, pooled statistics, seeding, bad input and a tiny real study."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from curvitrack.cli import main
from curvitrack.configbase import build_config
from curvitrack.control.mission_types import AttemptOutcome, LandingAttempt
from curvitrack.errors import InputError
from curvitrack.sim.chase_config import ChaseConfig, check_chase
from curvitrack.sim.chase_log import ChaseResult
from curvitrack.sim.chase_world import Contact
from curvitrack.studies.chase_study import (
    AttemptRecord,
    ChaseStudyConfig,
    classify,
    record,
    run_chase_study,
    summarise,
    turn_distances,
    write_outputs,
)
from curvitrack.studies.report import chase_goals


def _run(attempts, contact, modes=("follow",) * 4, rates=(0.0, 0.2, -0.3, 0.05)):
    n = len(modes)
    return ChaseResult(
        predictor="curvitrack",
        seed=0,
        t=np.arange(n) * 0.05,
        uav=np.zeros((n, 3)),
        deck=np.zeros((n, 3)),
        mode=list(modes),
        distance=np.arange(n, dtype=float),
        vessel_heading_rate=np.asarray(rates, dtype=float),
        marker_age=np.zeros(n),
        solve_time=np.zeros(n),
        command=np.zeros((n, 4)),
        events=[],
        attempts=attempts,
        contact=contact,
        measurements=n,
        frames=n,
        wall_time=1.0,
        real_time_factor=1.0,
    )


def _attempt(outcome):
    ended = None if outcome is None else AttemptOutcome(outcome)
    return LandingAttempt(start=1.0, end=2.0, outcome=ended, reason="")


TOUCHDOWN = Contact(3.0, "touchdown", 0.1, True)


def test_outcome_is_decided_by_the_first_landing_and_crashes_win():
    assert classify(_run([_attempt("touchdown")], TOUCHDOWN)) == "success"
    # aborted first, then landed on the retry: the attempt counts as aborted
    assert classify(_run([_attempt("abort"), _attempt("touchdown")], TOUCHDOWN)) == "aborted"
    assert classify(_run([_attempt("abort")], None)) == "aborted"
    crash = Contact(3.0, "crash", 1.4, False)
    assert classify(_run([_attempt("abort"), _attempt(None)], crash)) == "crashed"
    outside = Contact(3.0, "touchdown", 1.05, False)  # on the deck, beyond the success radius
    assert classify(_run([_attempt("abort")], outside)) == "missed"
    assert classify(_run([], None)) == "unfinished"  # never followed long enough to start
    assert classify(_run([_attempt(None)], None)) == "unfinished"  # still at the gate


def test_turn_distances_keep_follow_ticks_above_the_rate_threshold_only():
    run = _run([], None, modes=("follow", "follow", "landing", "follow"))
    # rates 0.0, 0.2, -0.3, 0.05: only tick 1 is a follow tick in a turn (tick 2 is landing)
    np.testing.assert_array_equal(turn_distances(run, 0.1), [1.0])


def _record(outcome, distances, time_to_land=None):
    return AttemptRecord(
        "curvitrack", 0, 0, 10.0, 11.0, outcome, "", time_to_land, outcome == "success", 0, None,
        np.asarray(distances, dtype=float), 10, 0, 20.0, 1.0,
    )  # fmt: skip


def test_summary_pools_distances_and_counts_outcomes_with_a_wilson_interval():
    records = [
        _record("success", [0.2, 0.4], 4.0),
        _record("success", [0.6], 6.0),
        _record("aborted", [1.2, 0.3]),
        _record("unfinished", []),
    ]
    s = summarise("curvitrack", records)
    assert s.counts == {"success": 2, "aborted": 1, "crashed": 0, "missed": 0, "unfinished": 1}
    assert s.median_turn_distance == pytest.approx(0.4)
    assert s.within_0_5 == pytest.approx(3 / 5) and s.within_1_0 == pytest.approx(4 / 5)
    assert s.mean_time_to_land == pytest.approx(5.0)
    low, high = s.success_interval
    assert low < 0.5 < high and 0.0 < low and high < 1.0
    assert s.as_json()["landings"] == {
        "attempts": 4, "success": 2, "aborted": 1, "crashed": 0, "missed": 0, "unfinished": 1,
    }  # fmt: skip


def test_landing_requests_are_seeded_equal_across_methods_and_inside_the_window():
    config = ChaseStudyConfig(landing_window=(5.0, 9.0))
    times = [config.landing_time(i) for i in range(20)]
    assert times == [config.landing_time(i) for i in range(20)]
    assert all(5.0 <= t <= 9.0 for t in times) and len(set(times)) == 20
    assert config.chase_config(7.0, "lkf12").landing_time == 7.0
    assert config.chase_config(7.0, "lkf12").duration == pytest.approx(7.0 + config.landing_budget)
    four = config.model_copy(update={"baseline_sensors": "four"})
    assert four.chase_config(7.0, "lkf12").sensors == ("apriltag", "uvdar", "gnss", "imu")
    assert four.chase_config(7.0, "curvitrack").sensors == ("apriltag",)


def test_the_study_holds_one_chase_template_that_every_attempt_derives_from():
    config = build_config(ChaseStudyConfig, {"chase": {"speed": 4.0, "vessel": "fast"}})
    attempt = config.chase_config(20.0, "curvitrack")
    assert (attempt.speed, attempt.uav_start, attempt.scenario) == (4.0, "following", "triangle")
    faster = config.with_chase(speed=4.5)
    assert faster.chase.speed == 4.5 and faster.attempts == config.attempts
    assert faster.chase.model_dump() == {**config.chase.model_dump(), "speed": 4.5}
    with pytest.raises(InputError, match="speed"):
        config.with_chase(speed=-1.0)
    # a study TOML of the flat layout names the table the field belongs in
    with pytest.raises(InputError, match=r"speed, sea_state: a setting of the closed loop.*chase"):
        build_config(ChaseStudyConfig, {"speed": 4.0, "sea_state": "calm"})


def test_bad_study_input_is_an_error_naming_the_field():
    with pytest.raises(InputError, match="landing_window"):
        build_config(ChaseStudyConfig, {"landing_window": (20.0, 10.0)})
    with pytest.raises(InputError, match="methods"):
        build_config(ChaseStudyConfig, {"methods": ["kalman"]})
    with pytest.raises(InputError, match="attempts"):
        build_config(ChaseStudyConfig, {"attempts": 0})
    # the vessel cannot hold it
    with pytest.raises(InputError, match="speed"):
        check_chase(ChaseConfig(speed=7.0))
    # the UAV (MRS 'slow' set, 1 m/s) cannot keep up with a 3 m/s deck
    with pytest.raises(InputError, match=r"speed.*horizontal speed bound"):
        check_chase(build_config(ChaseConfig, {"mpc": {"constraints": "slow"}}))
    # the camera cannot see the marker from the follow height
    with pytest.raises(InputError, match="follow_height"):
        check_chase(ChaseConfig(mission={"follow_height": 12.0, "search_height": 12.0}))
    with pytest.raises(InputError, match="sensors"):
        build_config(ChaseConfig, {"sensors": ["gnss"]})


@pytest.fixture(scope="module")
def tiny_study():
    config = ChaseStudyConfig(attempts=1, landing_window=(16.0, 16.0), landing_budget=8.0)
    return run_chase_study(config, workers=1, progress=False)


def test_a_tiny_study_runs_both_methods_and_lands(tiny_study, tmp_path):
    result = tiny_study
    assert set(result.summaries) == {"curvitrack", "lkf12"}
    for method, s in result.summaries.items():
        assert s.attempts == 1 and sum(s.counts.values()) == 1
        assert s.counts["crashed"] == 0
        assert s.turn_samples > 0 and 0.0 < s.median_turn_distance < 2.0
        assert result.examples[method].seed == 0
        # the paper's protocol: the UAV starts following, above the deck centre
        assert result.examples[method].distance[0] < 0.1
    # CurviTrack lands from a request on the straight after the first turn (3 m/s)
    assert result.summaries["curvitrack"].counts["success"] == 1
    written = write_outputs(tmp_path, result)
    for key in ("histogram", "example"):
        assert written[key].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    payload = json.loads(written["results"].read_text())
    assert payload["curvitrack"]["landings"]["attempts"] == 1
    rows = written["attempts"].read_text().splitlines()
    assert len(rows) == 3 and rows[0].startswith("method,index,seed")
    goals = chase_goals(result)
    assert [g.name for g in goals][2] == "zero crashes" and goals[2].met


def test_study_command_refuses_a_speed_beyond_the_vessel_before_any_run(tmp_path, capsys):
    code = main(
        ["study", "chase", "--attempts", "1", "--workers", "1", "--speed", "7", "--out",
         str(tmp_path), "--json", "--no-progress"]
    )  # fmt: skip
    assert code == 2  # 7 m/s is beyond the vessel: an error before any run
    assert "speed" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # nothing was run or stored


def _study_chase(tmp_path, toml: str, *options: str) -> int:
    config = tmp_path / "study.toml"
    config.write_text(toml)
    return main(
        ["study", "chase", "--workers", "1", "--out", str(tmp_path / "out"), "--no-progress",
         "--config", str(config), *options]
    )  # fmt: skip


def test_a_study_config_file_is_validated_naming_the_file_and_field(tmp_path, capsys):
    assert _study_chase(tmp_path, "[chase.mission]\nview_margin = -1.0\n") == 2
    err = capsys.readouterr().err
    assert "study.toml" in err and "chase.mission.view_margin" in err
    assert _study_chase(tmp_path, "[chase.mision]\nview_margin = 0.0\n") == 2
    assert "chase.mision" in capsys.readouterr().err
    assert _study_chase(tmp_path, "attempts = [\n") == 2
    assert "not valid TOML" in capsys.readouterr().err
    assert main(["study", "chase", "--out", str(tmp_path), "--config", str(tmp_path)]) == 2
    assert "--config" in capsys.readouterr().err


def test_command_line_options_override_the_config_file(tmp_path, capsys):
    # the file's attempts = 0 would be refused; --attempts 1 replaces it, so what is left to
    # refuse (before any run) is the file's speed, which no option overrides
    assert _study_chase(tmp_path, "attempts = 0\nspeed = 7.0\n", "--attempts", "1") == 2
    err = capsys.readouterr().err
    assert "speed" in err and "attempts" not in err
    # an option left at its default does not override the file
    assert _study_chase(tmp_path, "attempts = 0\n") == 2
    assert "attempts" in capsys.readouterr().err


def test_speed_sweep_writes_one_study_per_speed_and_the_summary(tmp_path, capsys):
    config = tmp_path / "tiny.toml"
    config.write_text("landing_window = [16.0, 16.0]\nlanding_budget = 4.0\n")
    out = tmp_path / "sweep"
    code = main(
        ["study", "chase", "--speeds", "3,3.5", "--attempts", "1", "--workers", "1",
         "--config", str(config), "--out", str(out), "--no-progress", "--json"]
    )  # fmt: skip
    assert code == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["speeds"] == [3.0, 3.5]
    for speed in ("3", "3.5"):
        per_speed = json.loads((out / f"chase-{speed}ms" / "results.json").read_text())
        assert per_speed["config"]["chase"]["speed"] == float(speed)
        assert printed[speed]["curvitrack"] == {k: per_speed["curvitrack"][k] for k in
                                                printed[speed]["curvitrack"]}  # fmt: skip
    assert (out / "speeds.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len((out / "speeds.md").read_text().splitlines()) == 2 + 2 * 2


def test_bad_sweep_speeds_are_errors_before_any_run(tmp_path, capsys):
    from curvitrack.studies.chase_sweep import check_speeds

    for bad, message in (([], "at least one"), ([3.0, -1.0], "positive"), ([3.0, 3.0], "repeated")):
        with pytest.raises(InputError, match=message):
            check_speeds(bad)
    out = str(tmp_path)
    assert main(["study", "chase", "--speeds", "3,fast", "--out", out]) == 2
    assert "--speeds" in capsys.readouterr().err
    assert main(["study", "chase", "--speeds", "3,4", "--speed", "3", "--out", out]) == 2
    assert "not both" in capsys.readouterr().err
    # 7 m/s is beyond the vessel: refused before the 3 m/s study runs
    assert main(["study", "chase", "--speeds", "3,7", "--out", out, "--no-progress"]) == 2
    assert "speed" in capsys.readouterr().err and not (tmp_path / "chase-3ms").exists()


def test_the_touchdown_speed_relative_to_the_deck_is_recorded_and_summarised():
    run = _run([_attempt("touchdown")], Contact(3.0, "touchdown", 0.1, True, vertical_speed=-0.4))
    assert record(run, 0, 10.0, 0.1).touchdown_speed == pytest.approx(0.4)
    crash = _run([_attempt("abort")], Contact(3.0, "crash", 3.0, False, vertical_speed=-1.0))
    assert record(crash, 0, 10.0, 0.1).touchdown_speed is None
    records = [
        dataclasses.replace(_record("success", []), touchdown_speed=v) for v in (0.2, 0.4, 0.9)
    ]
    s = summarise("curvitrack", [*records, _record("aborted", [])])
    assert s.touchdowns == 3 and s.touchdown_speed_median == pytest.approx(0.4)
    assert s.touchdown_speed_p95 == pytest.approx(np.percentile([0.2, 0.4, 0.9], 95))
    assert s.as_json()["touchdown_speed_p95_m_s"] == s.touchdown_speed_p95
