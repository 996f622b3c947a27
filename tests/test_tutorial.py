"""docs/tutorial.md runs as written: its Python blocks, in order, in one namespace."""

import re
from pathlib import Path

import matplotlib

TUTORIAL = Path(__file__).resolve().parent.parent / "docs" / "tutorial.md"


def test_the_tutorial_runs(capsys):
    matplotlib.use("Agg")
    blocks = re.findall(r"```python\n(.*?)```", TUTORIAL.read_text(), re.S)
    assert len(blocks) >= 8
    namespace = {}
    for k, code in enumerate(blocks):
        exec(compile(code, f"{TUTORIAL.name}, block {k + 1}", "exec"), namespace)
    assert namespace["robust"].theorem == "Theorem 3.2"
    assert "seat_acceleration" in capsys.readouterr().out
