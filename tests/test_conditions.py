"""The ladder of conditions (issue 12) and its command-line options."""

import json
import math

import numpy as np
import pytest

from curvitrack.cli import main
from curvitrack.configbase import build_config
from curvitrack.errors import InputError
from curvitrack.io.poselog import read_pose_log
from curvitrack.sim.conditions import CONDITIONS, conditions
from curvitrack.sim.disturbances import Disturbances
from curvitrack.sim.vessel_presets import vessel_preset
from curvitrack.studies.chase_study import ChaseStudyConfig
from curvitrack.studies.ladder import chase_values


def test_the_rungs_are_the_issue_table():
    """The values fixed in advance (issue 12's table); a change here is a change of the study."""
    ideal, vrx, rough = (conditions(name) for name in ("ideal", "vrx", "rough"))
    assert ideal.sea_state == vrx.sea_state == "vrx-task" and rough.sea_state == "rough"
    assert not ideal.disturbances.active and not ideal.localisation.active
    for rung, wind, current, position, attitude in (
        (vrx, (5.0, 1.0, 2.0), 0.2, (0.2, 30.0), (0.3, 5.0)),
        (rough, (10.0, 2.5, 2.0), 0.5, (0.5, 30.0), (0.5, 5.0)),
    ):
        w, loc = rung.disturbances.wind, rung.localisation
        assert (w.mean_speed, w.gust_std, w.gust_tau) == wind
        assert w.coefficients == (0.5, 0.5, 0.33)
        assert rung.disturbances.current.speed == current
        assert rung.disturbances.wave_forces.enabled
        assert (loc.position_sigma, loc.position_tau) == position
        assert (loc.attitude_sigma_deg, loc.attitude_tau) == attitude
    assert vrx.disturbances.wind.direction_deg == 240.0
    assert rough.disturbances.wind.direction_deg is None
    assert vrx.disturbances.current.direction_deg is None


def test_directions_are_random_per_seed_except_the_vrx_wind():
    wamv = vessel_preset("wamv")
    vrx = [Disturbances(conditions("vrx").disturbances, wamv, None, s) for s in (1, 2)]
    assert vrx[0].wind_direction == vrx[1].wind_direction == math.radians(240.0)
    assert vrx[0].current_direction != vrx[1].current_direction
    rough = [Disturbances(conditions("rough").disturbances, wamv, None, s) for s in (1, 2)]
    assert rough[0].wind_direction != rough[1].wind_direction


def test_unknown_rung_and_sea_state_override():
    with pytest.raises(InputError, match="valid conditions: ideal, vrx, rough"):
        conditions("storm")
    assert conditions("rough").with_sea_state("calm").sea_state == "calm"
    assert conditions("rough").with_sea_state(None) == CONDITIONS["rough"]
    with pytest.raises(InputError, match="valid sea states"):
        conditions("vrx").with_sea_state("storm")


def _simulate(out, *options):
    return main(
        ["simulate", "--scenario", "triangle", "--speed", "1.2", "--duration", "15",
         "--seed", "2", "--out", str(out), "--quiet", *options]
    )  # fmt: skip


def test_simulate_ideal_is_the_default_and_vrx_changes_the_run(tmp_path):
    assert _simulate(tmp_path / "default") == 0
    assert _simulate(tmp_path / "ideal", "--conditions", "ideal") == 0
    assert _simulate(tmp_path / "vrx", "--conditions", "vrx") == 0
    for name in ("truth.csv", "apriltag.csv"):
        assert (tmp_path / "default" / name).read_bytes() == (
            tmp_path / "ideal" / name
        ).read_bytes()
    ideal = read_pose_log(tmp_path / "ideal" / "truth.csv")
    vrx = read_pose_log(tmp_path / "vrx" / "truth.csv")
    assert np.max(np.hypot(vrx.x - ideal.x, vrx.y - ideal.y)) > 0.05
    settings = json.loads((tmp_path / "vrx" / "run.json").read_text())
    assert settings["conditions"] == "vrx" and settings["sea_state"] == "vrx-task"


def test_bad_rung_is_a_one_line_error_with_exit_2(tmp_path, capsys):
    for command in (
        ["simulate", "--scenario", "triangle", "--speed", "1", "--duration", "5"],
        ["study", "prediction"],
        ["study", "chase", "--attempts", "1", "--workers", "1"],
    ):
        code = main([*command, "--conditions", "storm", "--out", str(tmp_path / "x")])
        assert code == 2
        err = capsys.readouterr().err.strip()
        assert "unknown conditions 'storm'" in err and len(err.splitlines()) == 1


def test_the_chase_study_gets_the_rung_in_its_closed_loop():
    config = build_config(ChaseStudyConfig, chase_values(conditions("rough")))
    chase = config.chase_config(landing_time=12.0)
    assert chase.sea_state == "rough"
    assert chase.vessel_sim.disturbances == conditions("rough").disturbances
    assert chase.localisation == conditions("rough").localisation


def test_bench_sim_vessel_times_the_disturbed_run_beside_the_plain_one(capsys):
    assert main(["bench", "sim-vessel", "--duration", "5", "--repeats", "1", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["disturbed_median_s"] > 0.0 and result["median_s"] > 0.0


def test_a_negative_wind_in_a_study_config_file_names_the_field(tmp_path, capsys):
    config = tmp_path / "study.toml"
    config.write_text("[chase.vessel_sim.disturbances.wind]\nmean_speed = -3.0\n")
    code = main(
        ["study", "chase", "--workers", "1", "--out", str(tmp_path / "out"), "--no-progress",
         "--config", str(config)]
    )  # fmt: skip
    assert code == 2
    assert "chase.vessel_sim.disturbances.wind.mean_speed" in capsys.readouterr().err
