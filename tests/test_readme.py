"""The README's Python example runs as printed, on a log that the README's simulate line makes."""

from __future__ import annotations

import re
from pathlib import Path

from curvitrack.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    example = next(block for block in blocks if "LandingMPC(" in block)
    monkeypatch.chdir(tmp_path)
    simulate = "simulate --scenario figure8 --vessel wamv --speed 1.3 --duration 20 --seed 0"
    assert main([*simulate.split(), "--out", "run1", "--quiet"]) == 0
    capsys.readouterr()
    exec(compile(example, "README.md", "exec"), {})
    status, *command = capsys.readouterr().out.split(maxsplit=1)
    assert status == "optimal" and command
