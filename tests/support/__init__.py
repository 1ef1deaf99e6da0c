"""Helpers shared by the tests (importable as ``support``: pyproject puts ``tests/`` on pytest's ``pythonpath``).

Fixtures live in ``conftest.py``; everything else that more than one test
module uses lives here, once:

- :mod:`support.command`: the installed ``rovo`` entry point;
- :mod:`support.streams`: jittered timestamps and a streaming estimator stepped over samples;
- :mod:`support.dynamics`: random arm states and the torque from a model's matrices;
- :mod:`support.adaptive`: a moving arm's log, the adaptive observer's streaming form against its functional one;
- :mod:`support.bagfiles`: ROS 1 and ROS 2 bags of JointState;
- :mod:`support.fabricated`: study results with fabricated metrics.
- :mod:`support.code_blocks`: the fenced code blocks of a Markdown page, run as printed (README, docs/).
"""

from pathlib import Path

#: The project's root folder (where README.md and src/ are).
ROOT = Path(__file__).resolve().parents[2]
