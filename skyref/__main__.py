"""``python -m skyref``: the command line (``skyref.cli.console``)."""

from skyref.cli import console

console()
