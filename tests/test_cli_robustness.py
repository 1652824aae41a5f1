"""Bad input to the command line (issue 13): each case is a one-line error naming the file, field
or line with exit code 2, never a traceback, a result that only looks valid, or a clobbered file."""

from __future__ import annotations

import io
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from curvitrack.cli import main
from curvitrack.errors import InputError
from curvitrack.io.files import atomic_output, check_output_file, write_text
from curvitrack.io.poselog import PoseLog, read_pose_log, write_pose_log
from curvitrack.io.table import MAX_ABS_TIME_S

SRC = Path(__file__).resolve().parents[1] / "src" / "curvitrack"
#: bytes that are not UTF-8 (a PNG signature, then 0xff 0xfe): what a user's wrong file gives.
BINARY = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe\x00\x01" * 40
#: a CSV saved in Latin-1 by a spreadsheet program: a valid header, then an accented cell.
LATIN1 = "t,x,y,z,heading\n0,1,2,3,0\n0.1,1,2,3,0 caf\xe9\n".encode("latin-1")
#: outputs that cannot be written; "FILE/out" lies under a regular file (FileExistsError before).
UNWRITABLE = ("/proc/curvitrack-test/out", "/dev/full", "FILE/out")


def one_line_error(capsys, code: int, *needles: str) -> str:
    """Assert exit code 2 and a single stderr line with every needle; return the line."""
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert err.startswith("error: ")
    for needle in needles:
        assert needle in err, err
    return err


def pose_log(path: Path, n: int = 40, rate_hz: float = 10.0) -> Path:
    """A straight 1 m/s pose log of ``n`` rows."""
    t = np.arange(n) / rate_hz
    return write_pose_log(path, PoseLog(t=t, x=t, y=0 * t, z=0 * t, heading=0 * t))


# ------------------------------------------------------------------------------- text input
@pytest.mark.parametrize("content", [BINARY, LATIN1], ids=["binary", "latin-1"])
@pytest.mark.parametrize(
    "command", ["predict", "evaluate", "evaluate --truth", "plot", "import-log"]
)
def test_binary_or_non_utf8_input_is_a_one_line_error(tmp_path, capsys, command, content):
    bad = tmp_path / "bad.csv"
    bad.write_bytes(content)
    good = pose_log(tmp_path / "good.csv")
    out = str(tmp_path / "out.csv")
    argv = {
        "predict": ["predict", str(bad), "--out", out],
        "evaluate": ["evaluate", str(bad), "--methods", "curvitrack"],
        "evaluate --truth": ["evaluate", str(good), "--truth", str(bad), "--methods", "lkf12"],
        "plot": ["plot", str(good), str(bad), "--out", str(tmp_path / "p.png")],
        "import-log": ["import-log", "--format", "usv-csv", str(bad), "--out", out],
    }[command]
    one_line_error(capsys, main(argv), str(bad), "not a UTF-8 text file")
    assert not Path(out).exists() and not (tmp_path / "p.png").exists()


def test_a_byte_order_mark_is_accepted(tmp_path):
    plain = pose_log(tmp_path / "plain.csv")
    marked = tmp_path / "bom.csv"
    marked.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    np.testing.assert_array_equal(read_pose_log(marked).x, read_pose_log(plain).x)


def test_rows_longer_than_the_header_name_the_line(tmp_path, capsys):
    path = tmp_path / "long.csv"
    path.write_text("t,x,y,z,heading\n0,0,0,0,0\n0.1,0,0,0,0,7\n")
    with pytest.raises(InputError, match=r"line 3: has 6 fields, the header has 5"):
        read_pose_log(path)
    assert len(read_pose_log(path, skip_bad=True)) == 1
    trailing = tmp_path / "trailing.csv"  # empty trailing cells, as a spreadsheet writes them
    trailing.write_text("t,x,y,z,heading\n0,0,0,0,0,\n0.1,1,0,0,0,,\n")
    np.testing.assert_array_equal(read_pose_log(trailing).x, [0.0, 1.0])
    one_line_error(capsys, main(["plot", str(path), "--out", str(tmp_path / "p.png")]), "line 3")


@pytest.mark.parametrize("column", ["t", "t_received"])
def test_absurd_timestamps_name_the_line(tmp_path, column):
    from curvitrack.io.sensor_logs import read_sensor_log

    rows = {"t": ["0", "1e300"], "t_received": ["0.01", "1e300"]}
    path = tmp_path / "apriltag.csv"
    lines = ["t,x,y,z,heading,t_received"]
    lines += [f"{rows['t'][k] if column == 't' else k},0,0,0,0,{rows[column][k]}" for k in (0, 1)]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=rf"line 3: {column} = 1e\+300 s is beyond"):
        read_sensor_log(path, "apriltag")
    edge = tmp_path / "edge.csv"
    edge.write_text(f"t,x,y,z,heading\n{MAX_ABS_TIME_S:.0f},0,0,0,0\n")
    assert read_pose_log(edge).t[0] == MAX_ABS_TIME_S  # the bound itself is accepted


# ------------------------------------------------------------------------------- outputs
@pytest.mark.parametrize("where", UNWRITABLE)
@pytest.mark.parametrize(
    "command",
    ["predict", "plot", "import-log", "import-nmea", "simulate", "tune", "study prediction"],
)
def test_an_unwritable_out_is_a_one_line_error(tmp_path, capsys, command, where):
    log = str(pose_log(tmp_path / "log.csv"))
    where = where.replace("FILE", log)
    usv = tmp_path / "usv.csv"
    usv.write_text("time,lon,lat,heading\n0,119.16,26.06,0\n0.5,119.16,26.06001,0\n")
    picture = f"{where}.png" if "proc" in where else f"{where}/paths.png"
    argv = {
        "predict": ["predict", log, "--out", where],
        "plot": ["plot", log, "--out", picture],
        "import-log": ["import-log", "--format", "usv-csv", str(usv), "--out", where],
        "import-nmea": ["import-nmea", log, "--out", where],
        "simulate": ["simulate", "--scenario", "triangle", "--speed", "1", "--duration", "1"],
        "tune": ["tune", "--budget", "1", "--duration", "1", "--out", where],
        "study prediction": ["study", "prediction", "--duration", "20"],
    }[command]
    if command in ("simulate", "study prediction"):
        argv += ["--out", where]
    line = one_line_error(capsys, main(argv), where)
    assert any(why in line for why in ("cannot write", "not a regular file", "not a folder"))
    assert sorted(Path("/dev").glob("full?*")) == []  # nothing written beside the device


@pytest.mark.parametrize(
    "argv",
    [
        ["study", "chase", "--attempts", "1"],
        ["study", "chase", "--attempts", "1", "--speeds", "3,4"],
        ["reproduce", "--quick"],
    ],
    ids=["chase", "chase sweep", "reproduce"],
)
def test_study_outputs_are_checked_before_the_work(capsys, monkeypatch, argv):
    def never(*args, **kwargs):
        raise AssertionError("the study ran before its output folder was checked")

    from curvitrack.studies import chase_study, chase_sweep, prediction_study

    monkeypatch.setattr(chase_study, "run_chase_study", never)
    monkeypatch.setattr(chase_sweep, "run_speed_sweep", never)
    monkeypatch.setattr(prediction_study, "run_prediction_study", never)
    one_line_error(capsys, main([*argv, "--out", UNWRITABLE[0]]), "cannot write")


def test_an_interrupted_reproduce_leaves_no_stale_report(tmp_path, capsys, monkeypatch):
    from curvitrack.studies import prediction_study

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(prediction_study, "run_prediction_study", interrupted)
    report = write_text(tmp_path / "report.md", "# an earlier run\n")
    assert main(["reproduce", "--quick", "--out", str(tmp_path)]) == 130
    assert not report.exists()
    assert capsys.readouterr().err.strip() == "interrupted: outputs are whole or not written"


def test_outputs_are_atomic_and_an_error_never_clobbers_one(tmp_path):
    target = write_text(tmp_path / "table.md", "old\n")
    for failure in (RuntimeError("disk on fire"), KeyboardInterrupt()):
        with pytest.raises(type(failure)), atomic_output(target) as handle:
            handle.write("half of the new")
            raise failure
        assert target.read_text() == "old\n"
        assert sorted(p.name for p in tmp_path.iterdir()) == ["table.md"]  # no temporary left
    write_text(target, "new\n")
    assert target.read_text() == "new\n" and os.stat(target).st_mode & 0o044  # readable by all
    with pytest.raises(InputError, match="not a regular file"):
        check_output_file("/dev/null")
    folder = tmp_path / "folder.csv"
    folder.mkdir()
    with pytest.raises(InputError, match="is a folder"):
        write_text(folder, "x")


def test_every_writer_goes_through_the_atomic_helper():
    direct = re.compile(
        r"\.write_text\(|\.write_bytes\(|\.savefig\(\s*path|open\([^)]*['\"][wa]b?['\"]|"
        r"np\.savetxt\(\s*path"
    )
    offenders = [
        f"{path.relative_to(SRC)}:{number}: {line.strip()}"
        for path in SRC.rglob("*.py")
        if path.name != "files.py"
        for number, line in enumerate(path.read_text().splitlines(), start=1)
        if direct.search(line)
    ]
    assert not offenders, offenders


def test_an_os_error_while_writing_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    import curvitrack.plotting

    def full(*args, **kwargs):
        raise OSError(28, "No space left on device", str(tmp_path / "p.png"))

    monkeypatch.setattr(curvitrack.plotting, "plot_paths", full)
    log = str(pose_log(tmp_path / "log.csv"))
    code = main(["plot", log, "--out", str(tmp_path / "p.png")])
    one_line_error(capsys, code, "p.png: No space left on device")


def test_a_failing_predict_keeps_the_old_output(tmp_path, capsys):
    out = write_text(tmp_path / "pred.csv", "old\n")
    bad = tmp_path / "bad.csv"
    bad.write_bytes(BINARY)
    one_line_error(capsys, main(["predict", str(bad), "--out", str(out)]), str(bad))
    assert out.read_text() == "old\n"


def test_simulate_refuses_a_used_folder_and_force_removes_the_stale_sensor_logs(tmp_path, capsys):
    out = tmp_path / "run"
    base = ["simulate", "--scenario", "triangle", "--speed", "1", "--duration", "2", "--quiet"]
    assert main([*base, "--out", str(out)]) == 0
    assert {"truth.csv", "apriltag.csv", "gnss.csv", "imu.csv", "run.json"} <= {
        p.name for p in out.iterdir()
    }
    capsys.readouterr()
    (out / "notes.txt").write_text("mine")
    argv = [*base, "--sensors", "gnss", "--seed", "1", "--out", str(out)]
    one_line_error(capsys, main(argv), "not empty", "--force")
    assert main([*argv, "--force"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "gnss.csv",
        "notes.txt",
        "run.json",
        "truth.csv",
    ]


def test_import_log_of_several_inputs_into_a_csv_name_is_refused(tmp_path, capsys):
    for name in ("a.csv", "b.csv"):
        (tmp_path / name).write_text(
            "time,lon,lat,heading\n0,119.16,26.06,0\n1,119.16,26.06001,0\n"
        )
    out = tmp_path / "x.csv"
    argv = ["import-log", "--format", "usv-csv", str(tmp_path / "a.csv"), str(tmp_path / "b.csv")]
    one_line_error(
        capsys, main([*argv, "--out", str(out)]), "with 2 inputs the output must be a folder"
    )
    assert not out.exists()
    assert main([*argv, "--out", str(tmp_path / "poses")]) == 0
    assert sorted(p.name for p in (tmp_path / "poses").iterdir()) == ["a.csv", "b.csv"]


# ------------------------------------------------------------------------------- resources
def test_horizons_are_bounded_before_any_work(tmp_path, capsys):
    log = str(pose_log(tmp_path / "log.csv", n=2))
    out = str(tmp_path / "pred.csv")
    for horizons in ("1e6", "1e9", "1,1000"):
        code = main(["predict", log, "--horizons", horizons, "--out", out])
        one_line_error(capsys, code, "--horizons", "longer than the maximum horizon 600 s")
    code = main(["predict", log, "--method", "ukf3d", "--horizons", "1000", "--out", out])
    one_line_error(capsys, code, "maximum horizon")
    code = main(["evaluate", log, "--horizons", "700"])
    one_line_error(capsys, code, "maximum horizon")
    assert not Path(out).exists()


def test_simulated_durations_are_bounded_before_any_work(tmp_path, capsys):
    """`simulate --duration 1e9` ran on for hours (4e10 vessel steps) before the bound."""
    from curvitrack.configbase import build_config
    from curvitrack.sim.chase_config import ChaseConfig
    from curvitrack.sim.closed_loop import run_chase
    from curvitrack.sim.world import simulate_vessel

    out = tmp_path / "run"
    for extra in ([], ["--uav"]):
        argv = ["simulate", "--scenario", "figure8", "--speed", "1", "--duration", "1e9"]
        code = main([*argv, *extra, "--out", str(out)])
        one_line_error(capsys, code, "--duration", "longer than the longest run, 36000 s")
        assert not out.exists()
    with pytest.raises(InputError, match=r"vessel_sim\.max_duration"):
        simulate_vessel("figure8", "wamv", 1.0, 1e9, 0)
    config = build_config(ChaseConfig, {"duration": 1e9}, "test")
    with pytest.raises(InputError, match="longer than the longest run"):
        run_chase(config, "curvitrack", 0)


def test_the_output_size_is_bounded(tmp_path, capsys, monkeypatch):
    from curvitrack.cli import predictor_options

    monkeypatch.setattr(
        predictor_options, "LIMITS", predictor_options.PredictionLimits(max_output_rows=30)
    )
    log = str(pose_log(tmp_path / "log.csv", n=20))
    out = tmp_path / "pred.csv"
    code = main(["predict", log, "--horizons", "1,2", "--out", str(out)])
    one_line_error(capsys, code, "20 rows x 2 horizons = 40 predictions", "maximum 30")
    assert not out.exists()
    capsys.readouterr()
    assert main(["predict", log, "--horizons", "1", "--out", str(out)]) == 0
    assert capsys.readouterr().err == ""  # no progress bar when stderr is not a terminal
    assert out.read_text().count("\n") == 1 + 20  # header and one row per log row


def test_a_diverging_prediction_is_an_error_not_nan():
    from curvitrack.prediction.measurements import PoseMeasurement
    from curvitrack.prediction.registry import make_predictor, method_config

    ukf = make_predictor("ukf3d", method_config("ukf3d", ("apriltag",)))
    for k in range(3):
        ukf.update(PoseMeasurement(0.1 * k, 0.1 * k, 0.0, 0.0, 0.0))
    assert np.all(np.isfinite(ukf.predict([1.0, 2.0]).pose))
    with pytest.raises(InputError, match=r"ukf3d: the prediction .* s ahead is not finite"):
        ukf.predict([1.0, 1000.0])


def test_progress_bar_only_on_a_terminal_and_not_with_quiet():
    from curvitrack.cli.progress import progress

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    for stream, quiet, shown in ((Terminal(), False, True), (Terminal(), True, False)):
        assert list(progress(range(50), total=50, desc="predict", unit="meas", quiet=quiet,
                             stream=stream)) == list(range(50))  # fmt: skip
        assert ("predict" in stream.getvalue()) is shown
    pipe = io.StringIO()
    assert list(progress(range(5), total=5, desc="predict", unit="m", stream=pipe)) == [
        0,
        1,
        2,
        3,
        4,
    ]
    assert pipe.getvalue() == ""


# ------------------------------------------------------------------ results that look valid
def test_empty_method_lists_are_errors(capsys, tmp_path):
    log = str(pose_log(tmp_path / "log.csv"))
    one_line_error(capsys, main(["evaluate", log, "--methods", ""]), "--methods", "at least one")
    one_line_error(capsys, main(["evaluate", log, "--methods", " , "]), "--methods")
    one_line_error(capsys, main(["tune", "--methods", ""]), "--methods", "at least one")


def test_tune_checks_its_engine_options_before_simulating_the_family(capsys):
    one_line_error(capsys, main(["tune", "--workers", "0"]), "--workers must be >= 1")
    one_line_error(capsys, main(["tune", "--scheduler", "http://x:1"]), "unknown address scheme")
    code = main(["tune", "--on", "wamv", "--workers", "2"])
    one_line_error(capsys, code, "--workers and --scheduler need --on family")


def test_nothing_to_score_is_an_error_not_a_zero_mean(tmp_path, capsys):
    log = pose_log(tmp_path / "log.csv", n=40)  # 3.9 s
    code = main(["evaluate", str(log), "--methods", "lkf12", "--warmup", "10"])
    one_line_error(capsys, code, "nothing to score", "warm-up of 10 s")
    code = main(["study", "realdata", str(log), "--warmup", "10"])
    one_line_error(capsys, code, str(log), "nothing to score", "warm-up of 10 s")
    late = tmp_path / "late.csv"
    late.write_text("t,x,y,z,heading\n1000,0,0,0,0\n1001,1,0,0,0\n")
    code = main(["evaluate", str(log), "--truth", str(late), "--warmup", "0", "--methods", "lkf12"])
    one_line_error(capsys, code, "does not overlap")
    assert main(["evaluate", str(log), "--warmup", "0", "--methods", "lkf12", "--json"]) == 0
    assert '"count": 0' not in capsys.readouterr().out


# ------------------------------------------------------------------------------- Ctrl-C
STORE_FILES = ("study.sqlite", "study.sqlite-wal", "study.sqlite-shm")


def _children(pid: int) -> list[int]:
    """Child processes of ``pid`` (Linux /proc; empty elsewhere)."""
    found = []
    for task in Path(f"/proc/{pid}/task").glob("*/children"):
        found += [int(x) for x in task.read_text().split()]
    return found


def _running(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie (Linux /proc)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux /proc")
def test_sigint_stops_the_chase_study_at_once(tmp_path):
    """Ctrl-C while the pool runs: queued attempts are cancelled and the running ones ended,
    so the process exits long before the study could finish (2000 attempts, many minutes)."""
    out = tmp_path / "chase"
    command = [sys.executable, "-m", "curvitrack.cli", "study", "chase", "--attempts", "1000"]
    process = subprocess.Popen(
        [*command, "--workers", "2", "--no-progress", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        for _ in range(600):  # until the pool's workers run (polling, not a speed claim)
            if len(_children(process.pid)) >= 2 or process.poll() is not None:
                break
            time.sleep(0.1)
        assert process.poll() is None, process.communicate()
        workers = _children(process.pid)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=30)  # a liveness bound: the study needs minutes
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 130, err
    assert err.strip().splitlines() == ["interrupted: outputs are whole or not written"]
    # nothing but the study store (finished attempts, the resume point) is left
    assert not out.exists() or {p.name for p in out.iterdir()} <= set(STORE_FILES)
    for _ in range(100):  # the workers were ended too (no orphan goes on with its attempt)
        if not any(_running(pid) for pid in workers):
            break
        time.sleep(0.1)
    assert not [pid for pid in workers if _running(pid)]


def test_study_heave_checks_every_run_before_its_table(tmp_path, capsys):
    run, empty = tmp_path / "run", tmp_path / "empty"
    empty.mkdir()
    argv = ["simulate", "--scenario", "figure8", "--speed", "1", "--duration", "30"]
    assert main([*argv, "--sensors", "apriltag", "--out", str(run)]) == 0
    capsys.readouterr()
    assert main(["study", "heave", str(run), "--warmup", "20"]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[0].startswith("run") and "heave" in {line.split()[1] for line in table[1:]}
    for extra, needle in (
        ([str(empty)], "empty/truth.csv: pose log file not found"),
        (["--sensor", "gps"], "unknown sensor 'gps'"),
        (["--warmup", "-1"], "--warmup must be >= 0"),
    ):
        code = main(["study", "heave", str(run), *extra])
        captured = capsys.readouterr()
        assert captured.out == ""  # no half table before the error
        capsys_err = captured.err.strip()
        assert code == 2 and capsys_err.startswith("error: ") and needle in capsys_err
        assert len(capsys_err.splitlines()) == 1
