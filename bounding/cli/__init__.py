"""The command line (`bounding COMMAND`): the commands (main), their parsers (parser), the human tables
(table), C export (export_c) and the compile-ahead of the paper's gaits (precompile). `python -m bounding.cli`
is the `bounding` command."""
