"""`make docs`: stage the pages (docs/*.md and their pictures, the CLI reference from the parsers, the errata
from docs/validation.md) in build/docs, then mkdocs builds build/site."""
import pathlib
import shutil
import subprocess
import sys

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


def main() -> int:
    stage = ROOT / "build" / "docs"
    shutil.rmtree(stage, ignore_errors=True)
    stage.mkdir(parents=True)
    for page in [*(ROOT / "docs").glob("*.md"), *(ROOT / "docs").glob("*.png")]:
        shutil.copy(page, stage / page.name)
    (stage / "cli.md").write_text(cli_page())
    (stage / "errata.md").write_text(errata_page())
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml")],
                          cwd=ROOT).returncode


if __name__ == "__main__":
    raise SystemExit(main())
