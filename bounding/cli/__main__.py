"""`python -m bounding.cli`: the `bounding` command."""
from bounding.cli.main import entry

raise SystemExit(entry())
