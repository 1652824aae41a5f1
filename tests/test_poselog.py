import math

import numpy as np
import pytest

from curvitrack.errors import InputError
from curvitrack.io.poselog import PoseLog, read_pose_log, write_pose_log


def _log(n=50):
    t = np.linspace(0.0, 4.9, n)
    return PoseLog(
        t=t, x=np.cos(t), y=np.sin(t), z=0.1 * t, heading=t + math.pi / 2, extras={"vx": -np.sin(t)}
    )


def test_round_trip(tmp_path):
    log = _log()
    path = write_pose_log(tmp_path / "a.csv", log)
    back = read_pose_log(path)
    for name in ("t", "x", "y", "z", "heading"):
        np.testing.assert_allclose(getattr(back, name), getattr(log, name), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(back.extras["vx"], log.extras["vx"], atol=1e-9)
    assert np.all(back.heading < math.pi) and np.all(back.heading >= -math.pi)


def _write(tmp_path, text):
    path = tmp_path / "log.csv"
    path.write_text(text)
    return path


def test_missing_column_is_named(tmp_path):
    path = _write(tmp_path, "t,x,y,heading\n0,0,0,0\n")
    with pytest.raises(InputError, match=r"missing column.*z"):
        read_pose_log(path)


def test_non_number_names_line_and_column(tmp_path):
    path = _write(tmp_path, "t,x,y,z,heading\n0,0,0,0,0\n1,abc,0,0,0\n")
    with pytest.raises(InputError, match=r"line 3.*column x"):
        read_pose_log(path)


@pytest.mark.parametrize("second_t, reason", [("0", "repeats"), ("-1", "before")])
def test_repeated_or_unsorted_time_names_line(tmp_path, second_t, reason):
    path = _write(tmp_path, f"t,x,y,z,heading\n0,0,0,0,0\n{second_t},1,0,0,0\n2,1,0,0,0\n")
    with pytest.raises(InputError, match=f"line 3.*{reason}"):
        read_pose_log(path)


def test_skip_bad_counts_reasons(tmp_path):
    path = _write(
        tmp_path,
        "t,x,y,z,heading,note\n0,0,0,0,0,1\n0,1,0,0,0,1\n1,nan,0,0,0,1\n2,1,0,0,0,1\n1.5,1,0,0,0,1\n",
    )
    log = read_pose_log(path, skip_bad=True)
    assert list(log.t) == [0.0, 2.0]
    assert log.skipped.counts == {
        "repeated timestamp": 1,
        "non-numeric x": 1,
        "unsorted timestamp": 1,
    }
    assert "first at line 3" in log.skipped.summary()


def test_missing_file_and_empty_file(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_pose_log(tmp_path / "nope.csv")
    with pytest.raises(InputError, match="empty file"):
        read_pose_log(_write(tmp_path, ""))


def test_pose_log_rejects_nan_and_unsorted():
    with pytest.raises(InputError, match="column x is not finite at row 1"):
        PoseLog(t=[0, 1], x=[0, math.nan], y=[0, 0], z=[0, 0], heading=[0, 0])
    with pytest.raises(InputError, match="not strictly increasing"):
        PoseLog(t=[0, 0], x=[0, 0], y=[0, 0], z=[0, 0], heading=[0, 0])
