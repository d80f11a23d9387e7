"""The tutorial runs: every Python block of docs/tutorial.md, in order, in one namespace."""
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parent.parent


def test_the_tutorial_runs(capsys):
    text = (ROOT / "docs" / "tutorial.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 5
    namespace = {}
    for k, code in enumerate(blocks):
        exec(compile(code, f"docs/tutorial.md, block {k + 1}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "nonlinear T" in out and "fold" in out and "'computed': 4" in out
