"""Write the example log as a ROS 2 bag of ``sensor_msgs/JointState``, as a robot running ROS would record it.

The joints are named as the PUMA-560 URDF shipped with rovo names them
(``shoulder``, ``elbow``); the stamps start at an absolute ROS time; the
messages carry positions and efforts and no velocity. Needs ``rovo[bags]``.

Run: ``python3 examples/make_example_bag.py OUT`` (OUT: a folder for the ROS 2
bag, or a ``.mcap``, ``.db3`` or ROS 1 ``.bag`` file).
"""

from __future__ import annotations

import sys
from pathlib import Path

import rovo
from rovo.logs.bag_writer import bag_format, write_estimate_bag

HERE = Path(__file__).resolve().parent
T0_NS = 1_714_000_000_000_000_000  # an absolute ROS time (2024-04-24)


def main(out: Path) -> None:
    log = rovo.read_log(HERE / "puma560_2dof.csv", 2)
    names = ("shoulder", "elbow")  # the joints of rovo.models.urdf_path("puma560-2dof")
    write_estimate_bag(out, log.t, None, t0_ns=T0_NS, names=names, q=log.q, tau=log.tau, topic="/joint_states",
                       kind=bag_format(out, True) or "folder", storage="mcap")
    print(f"wrote {len(log)} JointState messages of {', '.join(names)} to {out} (topic /joint_states)")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "example_bag"))
