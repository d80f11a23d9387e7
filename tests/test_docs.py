"""The tutorial runs: every Python block of docs/tutorial.md, in order, in one namespace."""
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent


@pytest.mark.xdist_group("flexible")  # its n = 2 family shares the flows built for Figs. 2-5
def test_the_tutorial_runs(capsys):
    text = (ROOT / "docs" / "tutorial.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 5
    namespace = {}
    for k, code in enumerate(blocks):
        exec(compile(code, f"docs/tutorial.md, block {k + 1}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "nonlinear T" in out and "fold" in out and "'computed': 4" in out
