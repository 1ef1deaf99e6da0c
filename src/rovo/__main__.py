"""``rovo`` and ``python -m rovo``: the command line, with Ctrl-C and SIGTERM handled before it is imported.

The command line's modules (Typer, Rich, rovo's own) take a few tenths of a
second to import; :func:`main` installs the handlers of
:mod:`rovo._util.interrupts` first, so that a Ctrl-C during the imports ends
like any other: ``interrupted`` and exit code 130, no traceback.
"""

from __future__ import annotations


def _command_line() -> None:
    from rovo.cli import app

    app()


def main() -> None:
    """Run the command line (:data:`rovo.cli.app`) under :func:`rovo._util.interrupts.run`."""
    from rovo._util.interrupts import run

    run(_command_line)


if __name__ == "__main__":
    main()
