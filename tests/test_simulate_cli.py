import json

from curvitrack.cli import main
from curvitrack.io.poselog import read_pose_log
from curvitrack.io.sensor_logs import read_sensor_folder


def _run(out, seed=3):
    return main(
        [
            "simulate",
            "--scenario",
            "triangle",
            "--vessel",
            "wamv",
            "--speed",
            "1.2",
            "--duration",
            "20",
            "--seed",
            str(seed),
            "--out",
            str(out),
            "--quiet",
        ]
    )


def test_simulate_writes_truth_and_sensor_logs(tmp_path):
    assert _run(tmp_path / "a") == 0
    truth = read_pose_log(tmp_path / "a" / "truth.csv")
    for column in ("vx", "vy", "vz", "heading_rate"):
        assert column in truth.extras
    assert truth.t[-1] >= 19.9
    logs = read_sensor_folder(tmp_path / "a")
    assert set(logs) == {"apriltag", "uvdar", "gnss", "imu"}
    assert len(logs["apriltag"]) > 0.8 * 20 * 30  # 30 Hz, the follower keeps the tag in view
    settings = json.loads((tmp_path / "a" / "run.json").read_text())
    assert settings["seed"] == 3 and settings["scenario"] == "triangle"


def test_same_seed_same_files_other_seed_differs(tmp_path):
    assert _run(tmp_path / "a") == 0
    assert _run(tmp_path / "b") == 0
    assert _run(tmp_path / "c", seed=4) == 0
    for name in ("truth.csv", "apriltag.csv", "uvdar.csv", "gnss.csv", "imu.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    assert (tmp_path / "a" / "apriltag.csv").read_bytes() != (
        tmp_path / "c" / "apriltag.csv"
    ).read_bytes()


def test_bad_options_are_one_line_errors(tmp_path, capsys):
    base = ["simulate", "--speed", "1", "--duration", "5", "--out", str(tmp_path / "x"), "--quiet"]
    cases = [
        (["--scenario", "circle"], "valid scenarios"),
        (["--scenario", "figure8", "--vessel", "boat"], "valid vessels"),
        (["--scenario", "figure8", "--sensors", "apriltag,lidar"], "valid sensors"),
        (["--scenario", "figure8", "--sea-state", "storm"], "valid sea states"),
    ]
    for extra, message in cases:
        assert main(base + extra) == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err
    assert (
        main(
            [
                "simulate",
                "--scenario",
                "figure8",
                "--speed",
                "nan",
                "--duration",
                "5",
                "--out",
                str(tmp_path / "x"),
            ]
        )
        == 2
    )
    assert "--speed must be finite" in capsys.readouterr().err
    assert (
        main(
            [
                "simulate",
                "--scenario",
                "figure8",
                "--speed",
                "9",
                "--duration",
                "5",
                "--out",
                str(tmp_path / "x"),
            ]
        )
        == 2
    )
    assert "can follow paths at up to" in capsys.readouterr().err
