"""Ctrl-C and SIGTERM on the command line: unwind the command, then one line and the conventional exit code.

:func:`run` calls the command line with SIGINT and SIGTERM turned into a
``KeyboardInterrupt`` in the main thread, so that every ``finally`` and
``with`` block runs while the command unwinds (the temporaries of
:mod:`rovo._util.atomic` are removed, an Optuna trial is marked failed); further
SIGINTs and SIGTERMs are ignored while it does, and once the command has
ended (its outputs are then complete) while the process exits. Then it writes one line on
stderr, ``interrupted`` (SIGINT) or ``terminated`` (SIGTERM), and ends the
process with 130 or 143 (128 + the signal's number), without a traceback
(``os._exit`` once the streams are flushed: the command has unwound). An ``OSError``
that no command handled (a full disk, say) ends with one line ``error: ...``
and exit code 1.

The command line (:mod:`rovo.__main__`) calls :func:`run` before it imports
its modules, so a Ctrl-C while they load ends the same way. A signal that
arrives while the interpreter itself is still starting (its ``site``
imports), before any of rovo's code runs, has Python's default effect.

While a command runs, Python's warnings are written as one line each,
``warning: ...`` on stderr.
"""

from __future__ import annotations

import os
import signal
import sys
import warnings
from collections.abc import Callable
from typing import NoReturn

__all__ = ["EXIT_CODES", "MESSAGES", "run"]

#: Exit code after each signal.
EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}
#: The line written on stderr after each signal.
MESSAGES = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated"}


def run(main: Callable[[], object]) -> NoReturn:
    """Call ``main()`` (a Typer app) with SIGINT and SIGTERM handled as the module docstring says; exit.

    Once the command has ended (its outputs are complete then), SIGINT and
    SIGTERM are ignored while the process exits, so that a late signal
    changes neither the exit code nor the message.

    Parameters
    ----------
    main : callable
        The command line; it may exit through ``SystemExit`` (its exit code is
        kept unless a signal arrived).
    """
    received: list[int] = []
    ended = False

    def interrupt(signum, _frame):
        if ended or received:  # the process is exiting, or unwinding from an earlier signal
            return
        received.append(signum)
        raise KeyboardInterrupt

    for s in EXIT_CODES:
        signal.signal(s, interrupt)
    warnings.showwarning = _one_line
    outcome: SystemExit = SystemExit(0)
    try:
        main()
    except SystemExit as exc:  # Typer exits this way, also after a KeyboardInterrupt (code 130)
        outcome = exc
    except KeyboardInterrupt:  # not through Typer
        if not received:
            received.append(signal.SIGINT)
    except OSError as exc:
        sys.stderr.write(f"error: {exc}\n")
        outcome = SystemExit(1)
    finally:
        ended = True
        for s in EXIT_CODES:  # kept through Python's finalisation, which resets Python-level handlers
            signal.signal(s, signal.SIG_IGN)
    if received:
        sys.stderr.write(MESSAGES[received[0]] + "\n")
        _exit_now(EXIT_CODES[received[0]])
    raise outcome


def _one_line(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as the command line shows it: ``warning: MESSAGE`` on one line of stderr."""
    text = " ".join(str(message).split())
    (file or sys.stderr).write(f"warning: {text}\n")


def _exit_now(code: int) -> NoReturn:
    """End the process with ``code`` now, once the command has unwound and the streams are flushed.

    Not through ``SystemExit``: when the interrupt hit the import of an
    extension module, Python ends the process by SIGINT itself at exit,
    whatever exit code was asked for.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
