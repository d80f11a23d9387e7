"""`make docs`: stage the pages (docs/*.md and their pictures, the CLI reference from the parsers, the errata
from docs/validation.md) in build/docs, their TeX displays rendered to MathML (which browsers show natively),
then mkdocs builds build/site, and the build fails where a page would load anything from the network."""
import pathlib
import re
import shutil
import subprocess
import sys

DISPLAY = re.compile(r"^\$\$\n(.*?)\n\$\$$", re.M | re.S)  # a $$ ... $$ display, each $$ on its own line
REMOTE = re.compile(r"<(?:script|img|iframe|source)\b[^>]*\bsrc=[\"']?(?:https?:)?//|<link\b[^>]*\bhref=[\"']?"
                    r"(?:https?:)?//|@import\s+(?:url\()?[\"']?(?:https?:)?//|url\([\"']?(?:https?:)?//", re.I)

ROOT = pathlib.Path(__file__).resolve().parent.parent


def cli_page() -> str:
    from bounding.cli.main import parser

    ap = parser()
    out = ["# CLI reference", "", "From the parsers (`bounding COMMAND --help`).", "", "```text",
           ap.format_help().rstrip(), "```", ""]
    sub = next(a for a in ap._actions if a.dest == "command")
    for name, p in sub.choices.items():
        out += [f"## bounding {name}", "", "```text", p.format_help().rstrip(), "```", ""]
    return "\n".join(out)


def errata_page() -> str:
    """The paper's errata, as docs/validation.md states them (one source)."""
    text = (ROOT / "docs" / "validation.md").read_text()
    start = text.index("## Errata in the paper")
    end = text.find("\n## ", start + 3)
    return "# Errata in the paper\n" + text[start + len("## Errata in the paper"):end if end > 0 else None]


def mathml(text: str) -> str:
    """The page with each $$ TeX $$ display as a MathML block (latex2mathml), rendered at build time."""
    from latex2mathml.converter import convert

    return DISPLAY.sub(lambda m: convert(m.group(1), display="block"), text)


def remote_loads(site: pathlib.Path) -> list:
    """(file, the tag) of everything the built site would fetch from another host: scripts, stylesheets,
    fonts, images."""
    out = []
    for f in [*site.rglob("*.html"), *site.rglob("*.css")]:
        out += [(str(f.relative_to(site)), m.group(0)[:80]) for m in REMOTE.finditer(f.read_text(errors="replace"))]
    return out


CASES = ((1, 0.0, 0.0, "hopping"), (2, 0.5, -0.2, "bounding at 0.5 m/s"), (3, 1.0, -0.4, "bounding at 1.0 m/s"))
FIGURES = {"fig2": "Fig. 2: the flexible body's orbits", "fig3": "Fig. 3: families along k_t",
           "fig4": "Fig. 4: special points of the families", "fig5": "Fig. 5", "fig6": "Fig. 6: the gaits at k_t 250",
           "fig7": "Fig. 7: impulse, jump height and peak GRF along k_t", "fig8": "Fig. 8: fore/hind asymmetry",
           "figA1": "Fig. A1: the flexible body atlas with its curves of special points",
           "figB1": "Fig. B1: where the three cases' gaits exist and are stable, as curves of special points",
           "figB2": "Fig. B2: period doubling and the period-2 gaits",
           "figC1": "Fig. C1: the stride-to-stride controller, open and closed loop"}


def gallery(stage: pathlib.Path) -> str:
    """The gallery page: an animation of each of the paper's three cases (made here, k_t 250, E0 300 J) and
    each figure `make paper` has written into figures/, with the commands that make them."""
    import bounding as bd

    out = ["# Gallery", "", "The paper's three gait cases at k_t = 250 N m/rad, E0 = 300 J, animated (a quarter of real "
           "speed; arrows: the GRF to scale), made by `make docs` with", ""]
    for k, xd, thd, name in CASES:
        gait = bd.solve_gait(kt=250, E0=300, xdot=xd, thetadot=thd)
        bd.animate_gait(gait, stage / f"case{k}.gif", strides=2)
        out += [f"## Case {k}: {name}", "", f"`bounding animate gait --kt 250 --E0 300 --xdot {xd:g} --thetadot "
                f"{thd:g} --out case{k}.gif --strides 2`", "", f"![Case {k}](case{k}.gif)", ""]
    orbit = bd.solve_orbit(300.0, n=1, energy=300.0)
    bd.animate_orbit(orbit, stage / "orbit.gif", periods=2, speed=0.1)
    out += ["## The flexible body model (Fig. 1(b)): an orbit", "",
            "`bounding animate orbit --kt 300 --n 1 --energy 300 --out orbit.gif --periods 2 --speed 0.1`", "",
            "![The flexible body orbit](orbit.gif)", ""]
    found = [(name, title) for name, title in FIGURES.items() if (ROOT / "figures" / f"{name}.png").exists()]
    out += ["## The figures", "", "`make paper` writes each as PNG with the CSV behind it into figures/."
            + ("" if found else " (Run it before `make docs` to see them here.)"), ""]
    for name, title in found:
        shutil.copy(ROOT / "figures" / f"{name}.png", stage / f"{name}.png")
        out += [f"### {title}", "", f"![{title}]({name}.png)", ""]
    return "\n".join(out)


def main() -> int:
    stage = ROOT / "build" / "docs"
    shutil.rmtree(stage, ignore_errors=True)
    stage.mkdir(parents=True)
    for page in (ROOT / "docs").glob("*.png"):
        shutil.copy(page, stage / page.name)
    for page in (ROOT / "docs").glob("*.md"):
        (stage / page.name).write_text(mathml(page.read_text()))
    (stage / "cli.md").write_text(cli_page())
    (stage / "errata.md").write_text(errata_page())
    (stage / "gallery.md").write_text(gallery(stage))
    code = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml")],
                          cwd=ROOT).returncode
    remote = remote_loads(ROOT / "build" / "site") if code == 0 else []
    for where, tag in remote:
        print(f"docs: {where} loads from the network: {tag}", file=sys.stderr)
    return code or (1 if remote else 0)


if __name__ == "__main__":
    raise SystemExit(main())
