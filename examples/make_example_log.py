"""Write the example log: 4 s of the built-in puma560-2dof arm, simulated by rovo.

The arm follows a sum of sines under computed torque on an RK4 plant, sampled
at 250 Hz with the thesis's chapter-3 position noise (0.0818 deg)
(:func:`rovo.studies.excitation.synthesize_logs`). Two files:

* ``puma560_2dof.csv``: the log, ``t,q1,q2,tau1,tau2`` (s, rad, N m), as a
  robot would record it;
* ``puma560_2dof_truth.csv``: the simulated true velocity at each sample,
  ``t,v1,v2`` (rad/s), which a real log does not have.

Run from anywhere: ``python3 examples/make_example_log.py [FOLDER]`` (default:
this script's folder).
"""

from __future__ import annotations

import sys
from pathlib import Path

import rovo
from rovo.studies.excitation import synthesize_logs
from rovo.logs import write_log, write_velocities

MODEL, DURATION, RATE, SEED = "puma560-2dof", 4.0, 250.0, 0


def main(folder: Path) -> None:
    (run,) = synthesize_logs(rovo.models.load(MODEL), duration=DURATION, rate=RATE, seed=SEED)
    write_log(folder / "puma560_2dof.csv", run.log)
    write_velocities(folder / "puma560_2dof_truth.csv", run.log.t, run.v)
    print(f"wrote {len(run.log)} samples of {MODEL} to {folder}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent)
