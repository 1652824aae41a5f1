"""The study engine (Dask) and store (SQLite): same results for any worker count, resume,
refusal of a changed configuration, a killed client or worker, a hand-started cluster."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from curvitrack.cli import main
from curvitrack.errors import AttemptsFailed, InputError
from curvitrack.studies.chase_study import ChaseStudyConfig, attempts_of
from curvitrack.studies.engine import Attempt, Engine, submission_order
from curvitrack.studies.statistics import clopper_pearson_upper
from curvitrack.studies.store import open_store

BIN = Path(sys.executable).parent
TINY = 'methods = ["curvitrack"]\nlanding_window = [16.0, 16.0]\nlanding_budget = 4.0\n'


def draw(scale: float, seed: int) -> np.ndarray:
    """A seeded attempt that takes longer for low seeds (completion order != attempt order)."""
    time.sleep(0.05 * (5 - seed % 5))
    return scale * np.random.default_rng(seed).normal(size=4)


def fails(scale: float, seed: int) -> np.ndarray:
    if seed == 2:
        raise RuntimeError("attempt 2 breaks")
    return draw(scale, seed)


def attempts(function=draw) -> list[Attempt]:
    # costs out of attempt order: the cluster runs them in another order than the attempts'
    return [Attempt(f"{i:03d}", function, (i,), seed=i, method="m", cost=i % 3) for i in range(8)]


def test_a_cluster_gets_the_costliest_attempts_of_each_block_first_ties_in_their_order():
    assert [a.seed for a in submission_order(attempts())] == [2, 5, 1, 4, 7, 0, 3, 6]
    # blocks of 4 keep their order: an interrupted study has stored a prefix plus a block
    assert [a.seed for a in submission_order(attempts(), block=4)] == [2, 1, 0, 3, 5, 4, 7, 6]


def test_a_chase_attempt_costs_its_landing_request_time():
    config = ChaseStudyConfig(attempts=3)
    costs = [a.cost for a in attempts_of(config)]
    assert costs == [config.landing_time(i) for i in range(3) for _ in config.methods]


def describe(payload) -> tuple[str, dict]:
    return "success", {"first": float(payload[0])}


def test_results_are_the_same_in_process_and_on_two_workers(tmp_path):
    results = {}
    for workers in (1, 2):
        with Engine(workers) as engine, open_store(tmp_path / str(workers), {"a": 1}) as store:
            results[workers] = engine.run(attempts(), store, describe, progress=False, shared=2.0)
    assert len(results[1]) == 8
    for one, two in zip(results[1], results[2], strict=True):
        assert one.tobytes() == two.tobytes()
    with sqlite3.connect(tmp_path / "2" / "study.sqlite") as db:
        assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        rows = db.execute("SELECT key, seed, method, outcome FROM attempts ORDER BY key")
        assert [r[1] for r in rows] == list(range(8))


def dies_once(marker: str, scale: float, seed: int) -> np.ndarray:
    """Attempt 3 kills its worker process (SIGKILL) the first time it runs."""
    if seed == 3 and not os.path.exists(marker):
        Path(marker).write_text("killed")
        os.kill(os.getpid(), signal.SIGKILL)
    return draw(scale, seed)


@pytest.mark.skipif(os.name != "posix", reason="SIGKILL")
def test_a_worker_killed_mid_attempt_is_replaced_and_its_attempt_rerun(tmp_path):
    marker = str(tmp_path / "killed")
    work = [replace(a, function=dies_once, args=(marker, 1.0, *a.args)) for a in attempts()]
    with Engine(2) as engine, open_store(tmp_path / "store", {"a": 1}) as store:
        results = engine.run(work, store, describe, progress=False, shared=None)
    assert Path(marker).read_text() == "killed"  # a worker did die in attempt 3
    assert [r.tobytes() for r in results] == [draw(1.0, seed).tobytes() for seed in range(8)]


def cancelled_once(marker: str, scale: float, seed: int) -> np.ndarray:
    """Attempt 3's task has the cluster cancel it (for every client) the first time it runs."""
    if seed == 3 and not os.path.exists(marker):
        from distributed import Future, get_client, get_worker

        Path(marker).write_text("cancelled")
        client = get_client()
        key = get_worker().get_current_task()
        client.cancel([Future(key, client)], force=True)
        # return only once the scheduler has forgotten the task: its result then never reaches
        # the study's client, which sees the attempt cancelled (the bound only ends a hang)
        deadline = time.monotonic() + 60.0
        while client.run_on_scheduler(_knows, key=key) and time.monotonic() < deadline:
            time.sleep(0.01)
    return draw(scale, seed)


def _knows(key: str, dask_scheduler=None) -> bool:
    """Whether the scheduler still holds the task ``key``."""
    return key in dask_scheduler.tasks


def test_a_task_the_cluster_cancels_is_submitted_again(tmp_path):
    marker = str(tmp_path / "cancelled")
    work = [replace(a, function=cancelled_once, args=(marker, 1.0, *a.args)) for a in attempts()]
    with Engine(2) as engine, open_store(tmp_path / "store", {"a": 1}) as store:
        results = engine.run(work, store, describe, progress=False, shared=None)
    assert Path(marker).read_text() == "cancelled"
    assert [r.tobytes() for r in results] == [draw(1.0, seed).tobytes() for seed in range(8)]


def test_a_rerun_skips_stored_attempts_and_failed_ones_are_retried(tmp_path):
    with Engine(1) as engine, open_store(tmp_path, {"a": 1}) as store:
        with pytest.raises(AttemptsFailed, match="1 of 8"):
            engine.run(attempts(fails), store, describe, progress=False, shared=1.0)
        assert len(store.done()) == 7
        log = Path(store.rows(["002"])[0].log_path)
        assert "attempt 2 breaks" in log.read_text()
        calls = []

        def counting(scale, seed):
            calls.append(seed)
            return draw(scale, seed)

        again = engine.run(attempts(counting), store, describe, progress=False, shared=1.0)
    assert calls == [2]  # only the failed attempt ran again
    assert again[2].tobytes() == draw(1.0, 2).tobytes()


def test_the_progress_bar_counts_the_tallied_outcomes_stored_ones_included(tmp_path, capsys):
    def crash_if_positive(payload: np.ndarray) -> tuple[str, dict]:
        return ("crashed" if payload[0] > 0 else "success"), {}

    crashes = sum(draw(1.0, a.seed)[0] > 0 for a in attempts())
    assert 0 < crashes < 8
    with Engine(1) as engine, open_store(tmp_path, {"a": 1}) as store:
        first = attempts()[:4]
        engine.run(first, store, crash_if_positive, shared=1.0, tally=("crashed", "missed"))
        before = sum(draw(1.0, a.seed)[0] > 0 for a in first)
        assert capsys.readouterr().err.rstrip().endswith(f"failures=0, crashed={before}, missed=0]")
        engine.run(attempts(), store, crash_if_positive, shared=1.0, tally=("crashed", "missed"))
    assert capsys.readouterr().err.rstrip().endswith(f"failures=0, crashed={crashes}, missed=0]")


def test_a_changed_configuration_is_refused_naming_the_field(tmp_path):
    with open_store(tmp_path, {"speed": 4.0, "chase": {"mpc": {"horizon": 20}}}):
        pass
    with pytest.raises(InputError, match=r"chase\.mpc\.horizon \(stored 20, now 25\).*--restart"):
        with open_store(tmp_path, {"speed": 4.0, "chase": {"mpc": {"horizon": 25}}}):
            pass
    with open_store(tmp_path, {"speed": 5.0}, restart=True) as store:
        assert store.done() == set()


def test_a_store_that_is_not_sqlite_is_a_one_line_error(tmp_path):
    (tmp_path / "study.sqlite").write_bytes(b"not a database at all" * 10)
    with pytest.raises(InputError, match="study store"):
        with open_store(tmp_path, {}):
            pass


def test_clopper_pearson_upper_bounds():
    assert clopper_pearson_upper(0, 500) == pytest.approx(1 - 0.05 ** (1 / 500))
    assert clopper_pearson_upper(0, 2995) < 0.001 < clopper_pearson_upper(0, 2990)
    assert clopper_pearson_upper(3, 3) == 1.0
    # P(X <= 2 | p = bound) = 5 %
    from scipy.stats import binom

    assert binom.cdf(2, 100, clopper_pearson_upper(2, 100)) == pytest.approx(0.05)


def test_engine_options_are_checked(tmp_path, capsys):
    out = str(tmp_path / "x")
    assert main(["study", "chase", "--workers", "0", "--out", out]) == 2
    assert "--workers" in capsys.readouterr().err
    assert main(["study", "safety", "--scheduler", "localhost", "--out", out]) == 2
    assert "--scheduler" in capsys.readouterr().err
    assert main(["study", "chase", "--scheduler", "http://localhost:8786", "--out", out]) == 2
    assert "unknown address scheme 'http'" in capsys.readouterr().err
    for study in ("chase", "safety"):
        assert main(["study", study, "--methods", "curvitrack,nope", "--out", out]) == 2
        assert "--methods: unknown predictor 'nope'" in capsys.readouterr().err
    assert not Path(out).exists()  # refused before any work


# ------------------------------------------------------------------ real studies, real processes
def _chase(out: Path, config: Path, *options: str) -> list[str]:
    return [
        "study", "chase", "--attempts", "2", "--config", str(config), "--no-progress",
        "--out", str(out), *options,
    ]  # fmt: skip


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> tuple[Path, Path]:
    """The tiny study run uninterrupted in-process: its config file and output folder."""
    folder = tmp_path_factory.mktemp("reference")
    config = folder / "tiny.toml"
    config.write_text(TINY)
    assert main(_chase(folder / "out", config, "--workers", "1")) == 0
    return config, folder / "out"


def _same_tables(a: Path, b: Path) -> None:
    for name in ("table.md", "attempts.csv", "results.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def _stored(out: Path) -> int:
    try:
        with sqlite3.connect(out / "study.sqlite", timeout=1) as db:
            return db.execute("SELECT count(*) FROM attempts").fetchone()[0]
    except sqlite3.Error:
        return 0


@pytest.mark.skipif(os.name != "posix", reason="SIGKILL")
def test_a_client_killed_mid_study_resumes_to_the_uninterrupted_result(reference, tmp_path):
    config, expected = reference
    out = tmp_path / "out"
    command = [sys.executable, "-m", "curvitrack.cli", *_chase(out, config, "--workers", "1")]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(3000):  # until one attempt is stored (polling, not a speed claim)
            if _stored(out) >= 1 or process.poll() is not None:
                break
            time.sleep(0.1)
        assert process.poll() is None, "the study ended before it could be killed"
        process.send_signal(signal.SIGKILL)
        process.wait()
    finally:
        if process.poll() is None:
            process.kill()
    assert _stored(out) == 1 and not (out / "table.md").exists()
    with sqlite3.connect(out / "study.sqlite") as db:
        assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    assert main(_chase(out, config, "--workers", "1")) == 0
    _same_tables(expected, out)


def test_another_method_extends_a_stored_study_running_only_its_attempts(
    reference, tmp_path, monkeypatch
):
    """Also a store of the older layout, which kept ``methods`` in its configuration."""
    from curvitrack.studies import chase_study

    config, expected = reference
    out = tmp_path / "out"
    shutil.copytree(expected, out)
    with sqlite3.connect(out / "study.sqlite") as db:
        (text,) = db.execute("SELECT value FROM meta WHERE name = 'config'").fetchone()
        older = json.loads(text) | {"methods": ["curvitrack"]}
        db.execute("UPDATE meta SET value = ? WHERE name = 'config'", (json.dumps(older),))
        stored = db.execute("SELECT key, payload FROM attempts ORDER BY key").fetchall()
    ran = []
    real = chase_study.run_attempt

    def counted(study, method, index, keep_run=False):
        ran.append((method, index))
        return real(study, method, index, keep_run)

    monkeypatch.setattr(chase_study, "run_attempt", counted)
    # --methods overrides the settings file's methods (["curvitrack"])
    assert main(_chase(out, config, "--workers", "1", "--methods", "curvitrack,lkf12")) == 0
    assert ran == [("lkf12", 0), ("lkf12", 1)]  # CurviTrack's stored attempts did not run
    with sqlite3.connect(out / "study.sqlite") as db:
        now = dict(db.execute("SELECT key, payload FROM attempts").fetchall())
    assert all(now[key] == payload for key, payload in stored)
    added = ["3ms/0000000/lkf12", "3ms/0000001/lkf12"]
    assert sorted(now) == sorted([*(key for key, _ in stored), *added])
    table = (out / "table.md").read_text()
    assert "curvitrack" in table and "lkf12" in table


def test_a_changed_study_on_the_same_out_is_refused(reference, capsys):
    config, expected = reference
    assert main(_chase(expected, config, "--workers", "1", "--seed", "4")) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "seed (stored 0, now 4)" in err and "--restart" in err


def _start(*args: str, log: Path, env: dict | None = None) -> subprocess.Popen:
    return subprocess.Popen(
        [str(BIN / "dask"), *args], stdout=log.open("w"), stderr=log.open("a"), env=env
    )


@contextlib.contextmanager
def _hand_started_cluster(folder: Path, worker_envs: list[dict | None]) -> Iterator[str]:
    """``dask scheduler`` and one ``dask worker`` per environment, real processes; yields the
    scheduler's address once every worker has joined."""
    address_file = folder / "scheduler.json"
    scheduler = _start(
        "scheduler", "--port", "0", "--no-dashboard", "--scheduler-file", str(address_file),
        log=folder / "scheduler.log",
    )  # fmt: skip
    workers = []
    try:
        for _ in range(600):  # until the scheduler wrote its address
            if address_file.exists() and address_file.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(address_file.read_text())["address"]
        for n, env in enumerate(worker_envs):
            options = ("--nthreads", "1", "--nworkers", "1", "--no-dashboard")
            log = folder / f"worker{n}.log"
            workers.append(_start("worker", address, *options, log=log, env=env))
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(len(worker_envs), timeout=300)
        yield address
    finally:
        for process in [*workers, scheduler]:
            process.terminate()
        for process in [*workers, scheduler]:
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()


def test_a_hand_started_scheduler_and_two_workers_give_the_same_table(reference, tmp_path):
    config, expected = reference
    out = tmp_path / "out"
    with _hand_started_cluster(tmp_path, [None, None]) as address:
        assert main(_chase(out, config, "--scheduler", address)) == 0
    _same_tables(expected, out)


def test_a_worker_with_other_code_ends_the_study_before_it_stores_anything(
    reference, tmp_path, capsys, monkeypatch
):
    """A worker that imports a copy of curvitrack with one file changed (an older checkout on a
    node, say): refused before the first attempt, and by every task (a worker that joins after
    that check)."""
    import curvitrack
    from curvitrack.studies import engine
    from curvitrack.studies.worker_code import MISMATCH, checked_task, code_identity

    config, _ = reference
    other = tmp_path / "other"
    shutil.copytree(
        Path(curvitrack.__file__).parent, other / "curvitrack",
        ignore=shutil.ignore_patterns("__pycache__"),
    )  # fmt: skip
    with (other / "curvitrack" / "studies" / "chase_study.py").open("a") as changed:
        changed.write("# another version\n")
    env = os.environ | {"PYTHONPATH": str(other)}
    out = tmp_path / "out"
    with _hand_started_cluster(tmp_path, [env]) as address:
        assert main(_chase(out, config, "--scheduler", address)) == 2
        err = capsys.readouterr().err
        assert "1 of 1 workers run other code than this client" in err
        assert _stored(out) == 0

        from distributed import Client

        with Client(address, timeout=60) as client:
            (theirs,) = client.run(lambda: code_identity()).values()  # the copy's code_identity
            assert theirs != code_identity() and theirs.startswith("curvitrack files ")
            assert client.submit(checked_task(theirs), divmod, (7, 2)).result() == (3, 1)
            with pytest.raises(RuntimeError, match=MISMATCH):
                client.submit(checked_task(code_identity()), divmod, (7, 2)).result()

        monkeypatch.setattr(engine, "check_workers_code", lambda client, expected: None)
        assert main(_chase(out, config, "--scheduler", address)) == 2
        assert MISMATCH in capsys.readouterr().err
        assert _stored(out) == 0


def test_the_safety_campaign_reports_rates_bounds_and_distributions(reference, tmp_path):
    import json

    config, _ = reference
    out = tmp_path / "safety"
    args = ["study", "safety", "--attempts", "1", "--workers", "1", "--config", str(config)]
    assert main([*args, "--no-progress", "--out", str(out)]) == 0
    report = json.loads((out / "safety.json").read_text())
    curvitrack = report["curvitrack"]
    assert curvitrack["attempts"] == 1 and report["config"]["chase"]["speed"] == 4.0
    for outcome in ("crashed", "missed", "aborted"):
        rate = curvitrack[f"{outcome}_rate"]
        assert rate["upper_bound"] == clopper_pearson_upper(rate["events"], 1)
    assert set(curvitrack["touchdown_speed"]) == {"unit", "n", "p50", "p95", "p99"}
    assert (out / "safety_histograms.png").read_bytes()[:4] == b"\x89PNG"
    assert "crash rate" in (out / "safety.md").read_text()
    # the default world is the ladder's vrx rung: its wind, current and UAV localisation error
    assert "conditions vrx" in (out / "safety.md").read_text()
    chase = report["config"]["chase"]
    assert chase["vessel_sim"]["disturbances"]["wind"]["mean_speed"] == 5.0
    assert chase["localisation"]["position_sigma"] == 0.2


def test_a_report_of_the_stored_attempts_is_the_report_of_their_prefix(reference, tmp_path, capsys):
    """--report runs nothing: a finished campaign's report is its own; with attempt 1 missing
    (still running, say), it is the report of the one-attempt campaign before the gap."""
    config, _ = reference
    out, shorter = tmp_path / "campaign", tmp_path / "shorter"
    run = ["study", "safety", "--workers", "1", "--no-progress", "--config", str(config)]
    assert main([*run, "--attempts", "3", "--out", str(out)]) == 0
    finished = {name: (out / name).read_bytes() for name in ("safety.json", "attempts.csv")}
    capsys.readouterr()
    assert main(["study", "safety", "--report", "--out", str(out)]) == 0
    assert "curvitrack 3 of 3 stored" in capsys.readouterr().err
    for name, content in finished.items():
        assert (out / name).read_bytes() == content, name

    assert main([*run, "--attempts", "1", "--out", str(shorter)]) == 0
    with sqlite3.connect(out / "study.sqlite") as db:
        db.execute("DELETE FROM attempts WHERE key = '4ms/0000001/curvitrack'")
    capsys.readouterr()
    assert main(["study", "safety", "--report", "--out", str(out)]) == 0
    assert "curvitrack 1 of 2 stored" in capsys.readouterr().err
    for name in ("safety.json", "attempts.csv"):
        assert (out / name).read_bytes() == (shorter / name).read_bytes(), name

    for refused in (["--seed", "1"], ["--workers", "2"], ["--methods", "lkf12"]):
        assert main(["study", "safety", "--report", "--out", str(out), *refused]) == 2
    err = capsys.readouterr().err
    assert "drop --seed" in err and "drop --workers" in err and "no attempt of lkf12" in err
