"""The installed ``rovo`` entry point, for tests that run the real command line in a subprocess."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path


def rovo_command() -> list[str]:
    """The installed ``rovo`` entry point (the console script beside this interpreter, else ``python -m rovo``)."""
    script = Path(sys.executable).parent / "rovo"
    if script.is_file():
        return [str(script)]
    found = shutil.which("rovo")
    return [found] if found else [sys.executable, "-m", "rovo"]
