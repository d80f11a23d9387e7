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


def test_the_site_renders_its_equations_at_build_time_and_loads_nothing_remote(tmp_path):
    """docs/build.py: every $$ display of the equations page becomes MathML (no MathJax from a CDN: the site
    works offline), mkdocs.yml names no remote script, font or stylesheet, and the built site's check finds
    a remote load where there is one (and not the MathML namespace)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("docs_build", ROOT / "docs" / "build.py")
    build = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build)
    text = (ROOT / "docs" / "equations.md").read_text()
    displays = text.count("\n$$\n") // 2
    page = build.mathml(text)
    assert displays > 50 and "$$" not in page and page.count('<math xmlns="http://www.w3.org/1998/Math/MathML" '
                                                               'display="block">') == displays
    assert "http" not in (ROOT / "mkdocs.yml").read_text()
    (tmp_path / "a.html").write_text(page[:2000] + '<script src="https://cdn.example/x.js"></script>')
    (tmp_path / "b.css").write_text("@import url('https://fonts.example/css');")
    assert [f for f, _ in build.remote_loads(tmp_path)] == ["a.html", "b.css"]
    (tmp_path / "a.html").write_text(page[:2000])
    (tmp_path / "b.css").unlink()
    assert build.remote_loads(tmp_path) == []
