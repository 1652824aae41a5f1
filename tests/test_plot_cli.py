import numpy as np

from curvitrack.cli import main
from curvitrack.io.poselog import PoseLog, write_pose_log


def test_plot_writes_png(tmp_path, capsys):
    t = np.linspace(0, 10, 101)
    a = write_pose_log(
        tmp_path / "truth.csv", PoseLog(t=t, x=np.cos(t), y=np.sin(t), z=0 * t, heading=t)
    )
    b = write_pose_log(
        tmp_path / "tag.csv",
        PoseLog(t=t[::3], x=np.cos(t[::3]) + 0.05, y=np.sin(t[::3]), z=0 * t[::3], heading=t[::3]),
    )
    out = tmp_path / "paths.png"
    assert main(["plot", str(a), str(b), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote" in capsys.readouterr().out


def test_plot_bad_input_is_one_line_error(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y\n0,0,0\n")
    assert main(["plot", str(bad), "--out", str(tmp_path / "p.png")]) == 2
    err = capsys.readouterr().err
    assert "missing column" in err and "Traceback" not in err
    assert main(["plot", str(bad), "--out", str(tmp_path / "p.jpg")]) == 2
