"""Experiments run one after another or in worker processes: the same results, in the order asked for."""

from __future__ import annotations

import pytest

from rovo._util.progress import Progress
from rovo.studies.runner import available_cores, run_experiments


@pytest.mark.slow
def test_processes_give_the_serial_results(tmp_path):
    names, seeds = ["servo", "pd-step"], [0]
    serial = run_experiments(names, seeds, jobs=1, folder=tmp_path / "serial")
    parallel = run_experiments(names, seeds, jobs=2, folder=tmp_path / "parallel")
    assert [f.result.name for f in parallel] == names
    for a, b in zip(serial, parallel):
        assert a.result.to_json() == b.result.to_json()
        assert a.result.findings == b.result.findings and a.figures == b.figures
        assert (tmp_path / "parallel" / b.result.name / "metrics.json").read_text() == \
               (tmp_path / "serial" / a.result.name / "metrics.json").read_text()


def test_progress_of_every_experiment_reaches_the_display(tmp_path):
    class Recording(Progress):
        def __init__(self):
            super().__init__("quiet")
            self.events = []

        def start(self, name, detail="", *, measured=True):
            self.events.append(("start", name))

        def update(self, name, fraction=None, detail=None):
            self.events.append(("update", name))

        def finish(self, name, summary=""):
            self.events.append(("finish", name))
            return 0.0

    progress = Recording()
    run_experiments(["servo", "pd-step"], [0], jobs=2, progress=progress)
    for name in ("servo", "pd-step"):
        kinds = [kind for kind, n in progress.events if n == name]
        assert kinds[0] == "start" and kinds[-1] == "finish" and kinds.count("finish") == 1
    assert ("update", "pd-step") in progress.events  # it reports each of its methods from its worker


def test_jobs_and_cores():
    assert available_cores() >= 1
    with pytest.raises(ValueError, match="jobs must be >= 1"):
        run_experiments(["servo"], [0], jobs=0)
