"""An experiment's methods simulated one after another, reporting progress between them."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from rovo._util.progress import ProgressCallback, silent
from rovo.sim import Trace


def simulate_methods(
    gains: dict[str, dict], simulate_method: Callable[[str, dict, Sequence[int]], Trace], seeds: Sequence[int],
    progress: ProgressCallback = silent,
) -> dict[str, Trace]:
    """``{method: simulate_method(method, gains[method], seeds)}``, in the order of ``gains``.

    Before each method ``progress`` is told the fraction of methods done and
    the method's name.
    """
    traces = {}
    for k, (method, method_gains) in enumerate(gains.items()):
        progress(k / len(gains), method)
        traces[method] = simulate_method(method, method_gains, seeds)
    return traces
