"""The closed loop: following, a landing, reproducibility and bad input (short runs)."""

from __future__ import annotations

import numpy as np
import pytest

from curvitrack.configbase import build_config
from curvitrack.errors import InputError
from curvitrack.sim.chase_config import ChaseConfig
from curvitrack.sim.closed_loop import run_chase


@pytest.fixture(scope="module")
def follow_run():
    config = ChaseConfig(scenario="straight", duration=12.0, sea_state="vrx-task")
    return run_chase(config, "curvitrack", seed=3)


def test_following_a_straight_run_stays_over_the_deck(follow_run):
    r = follow_run
    settled = r.t > 4.0
    assert r.contact is None and not r.failures
    assert set(r.mode[int(np.argmax(settled)) :]) == {"follow"}
    # the deck stays well inside the 1.0 m success radius while following
    assert r.distance[settled].max() < 0.3
    height = r.uav[settled, 2] - r.deck[settled, 2] - ChaseConfig().mission.gear_height
    np.testing.assert_allclose(height, ChaseConfig().mission.follow_height, atol=0.2)
    assert r.measurements > 0.9 * r.frames  # the marker is seen in nearly every frame


def test_landing_on_a_calm_straight_run_succeeds():
    config = ChaseConfig(scenario="straight", duration=15.0, sea_state="calm", landing_time=3.0)
    r = run_chase(config, "curvitrack", seed=1)
    assert r.contact is not None and r.contact.kind == "touchdown" and r.success
    assert r.contact.offset < config.mission.success_radius
    assert [a.outcome for a in r.attempts] == ["touchdown"]
    assert r.contact.t > 3.0 and r.t[-1] <= r.contact.t


def test_a_run_can_start_already_following():
    config = ChaseConfig(scenario="straight", duration=2.0, speed=4.0, uav_start="following")
    r = run_chase(config, "curvitrack", seed=2)
    assert r.mode[1] == "follow"  # over the deck from the first frame
    assert r.distance.max() < 0.3  # moving with the deck: no catching up
    ahead = run_chase(config.model_copy(update={"uav_start": "ahead"}), "curvitrack", seed=2)
    assert ahead.distance[0] > 1.0


def test_a_run_is_reproducible_with_its_seed(follow_run):
    config = ChaseConfig(scenario="straight", duration=12.0, sea_state="vrx-task")
    again = run_chase(config, "curvitrack", seed=3)
    np.testing.assert_array_equal(again.uav, follow_run.uav)
    np.testing.assert_array_equal(again.deck, follow_run.deck)
    assert again.mode == follow_run.mode
    other = run_chase(config.model_copy(update={"duration": 2.0}), "curvitrack", seed=4)
    assert not np.array_equal(other.deck[:, 2], follow_run.deck[: len(other.t), 2])


def test_bad_chase_input_is_an_error_naming_it():
    with pytest.raises(InputError, match=r"valid predictors: .*curvitrack"):
        run_chase(ChaseConfig(duration=1.0), "kalman", seed=0)
    with pytest.raises(InputError, match="scenario"):
        build_config(ChaseConfig, {"scenario": "circle"})
    with pytest.raises(InputError, match="control_rate"):
        build_config(ChaseConfig, {"control_rate": 30.0})
    with pytest.raises(InputError, match="seed"):
        run_chase(ChaseConfig(duration=1.0), "curvitrack", seed=-1)
    with pytest.raises(InputError, match="follow_height"):
        run_chase(
            ChaseConfig(duration=1.0, mission={"follow_height": 12.0, "search_height": 12.0}),
            "curvitrack",
            seed=0,
        )


def test_the_baselines_can_fuse_four_sensors_and_curvitrack_refuses_gnss():
    four = ChaseConfig(
        scenario="straight", duration=4.0, sensors=("apriltag", "uvdar", "gnss", "imu")
    )
    r = run_chase(four, "lkf12", seed=2)
    assert not r.failures and r.contact is None
    assert r.distance[r.t > 3.0].max() < 0.5  # it follows on the fused estimate
    with pytest.raises(InputError, match="CurviTrack uses pose sensors only"):
        run_chase(four, "curvitrack", seed=2)


def test_the_mission_gets_the_uav_response_time_from_its_velocity_gain():
    from curvitrack.sim.chase_config import vehicle_limits

    config = ChaseConfig()
    assert vehicle_limits(config).vertical_response_time == pytest.approx(
        1.0 / config.uav.controller.kv_z
    )
    with pytest.raises(InputError, match="kv_z"):
        vehicle_limits(build_config(ChaseConfig, {"uav": {"controller": {"kv_z": 0.0}}}))


def test_bench_sim_times_a_baseline_tree_beside_this_one(capsys):
    import json
    from pathlib import Path

    import curvitrack
    from curvitrack.cli import main

    src = str(Path(curvitrack.__file__).resolve().parents[1])
    assert main(["bench", "sim", "--duration", "1", "--repeats", "1", "--json"]) == 0
    alone = json.loads(capsys.readouterr().out)
    assert alone["real_time_factor"] > 0.0 and alone["cpu_real_time_factor"] > 0.0
    args = ["bench", "sim", "--duration", "1", "--repeats", "1", "--baseline", src, "--json"]
    assert main(args) == 0
    compared = json.loads(capsys.readouterr().out)
    # The same tree on both sides: the same chases, so the same follow distances.
    assert compared["same_follow_distances"] == 1.0
    assert compared["new_median_follow_distance_m"] == alone["median_follow_distance_m"]
    assert compared["speedup_wall"] > 0.0 and compared["old_cpu_real_time_factor"] > 0.0


def test_the_qpmad_and_daqp_backends_fly_the_same_chase():
    mpc = ChaseConfig().mpc.model_dump()
    runs = [
        run_chase(
            build_config(
                ChaseConfig,
                {"scenario": "triangle", "duration": 4.0, "mpc": mpc | {"solver": solver}},
                "options",
            ),
            "curvitrack",
            3,
        )
        for solver in ("qpmad", "daqp")
    ]
    assert runs[0].failures == runs[1].failures == []
    np.testing.assert_allclose(runs[0].uav, runs[1].uav, atol=1e-8)
    assert runs[0].measurements == runs[1].measurements > 0
