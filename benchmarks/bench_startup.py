"""Start-up of the command line, as a ratio to the start-up of Typer itself.

Prints the median wall time of ``rovo --help`` (run as ``python -m rovo
--help``) over several fresh interpreters, beside that of ``python -c
"import typer"``, and their ratio; the target is 3x or less. Run from a
checkout with ``src`` on ``PYTHONPATH`` or with rovo installed.

Run: ``python benchmarks/bench_startup.py [--runs 15]``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time


def median_wall_s(args: list[str], runs: int) -> float:
    """Median wall time of ``python ARGS`` in a fresh interpreter, over ``runs`` runs (after one warm-up)."""
    cmd = [sys.executable, *args]
    subprocess.run(cmd, check=True, capture_output=True)  # warm the file cache
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15, help="fresh interpreters per command (default 15)")
    runs = parser.parse_args().runs
    typer_s = median_wall_s(["-c", "import typer"], runs)
    rovo_s = median_wall_s(["-m", "rovo", "--help"], runs)
    import_s = median_wall_s(["-c", "import rovo"], runs)
    print(f"python -c 'import typer': {typer_s * 1e3:7.1f} ms")
    print(f"python -c 'import rovo':  {import_s * 1e3:7.1f} ms  ({import_s / typer_s:.2f}x typer)")
    print(f"rovo --help:              {rovo_s * 1e3:7.1f} ms  ({rovo_s / typer_s:.2f}x typer; target <= 3x)")


if __name__ == "__main__":
    main()
