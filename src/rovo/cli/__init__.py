"""The ``rovo`` command line: a thin layer over the library, one module per command.

Each command parses its options, calls one library function and prints or
writes the result. Bad input ends with a one-line error on stderr and exit
code 2; Ctrl-C with ``interrupted`` and exit code 130
(:mod:`rovo._util.interrupts`). Outputs are checked before a command starts
work and written atomically (:mod:`rovo._util.atomic`,
:func:`~rovo.cli.common.writes_output`). The shared pieces are
:mod:`~rovo.cli.common` and :mod:`~rovo.cli.arms`.
"""

from __future__ import annotations

# importing a command module registers its command, in this order in --help
from rovo.cli import run, catalogue, estimate, inspection, noise, stability, tune, identify  # noqa: F401, I001
from rovo.cli.common import app, in_option_terms, parse_seeds

__all__ = ["app", "in_option_terms", "parse_seeds"]
