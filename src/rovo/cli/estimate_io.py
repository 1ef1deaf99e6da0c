"""What ``rovo estimate`` reads and writes beside the estimate: the log with its joints' names, the CSV or bag out, the plot.

* The log is read with the names of its joints where the log or the model
  has them (a bag's ``JointState`` names, a URDF's joints; ``--joints``), and
  with its own velocity where it logs one (a bag's ``velocity``, a CSV log's
  ``v<k>`` or ``<joint>.velocity`` columns), for the plot. Without a model
  (a model-free method) the number of joints is the log's: a CSV log's
  ``q1..qn`` columns, a bag's joints in its first message (or ``--joints``).
* The output is a CSV file ``t,<joint>.velocity,...`` (``t,v1..vn`` where
  no joint is named), or, for a bag's estimate, a bag
  (:mod:`rovo.logs.bag_writer`): ``.bag``, ``.db3``, ``.mcap`` or a folder.
* ``--plot FILE`` draws the estimate (:mod:`rovo.report.estimate_plot`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rovo.cli.common import console, fail, parse_names

__all__ = ["EstimateInput", "check_plot", "output_is_folder", "read_estimate_input", "write_estimate"]


@dataclass(frozen=True)
class EstimateInput:
    """The log of ``rovo estimate`` and what its outputs need of it."""

    log: object  # rovo.logs.Log
    names: tuple | None  # the joints' names, or None (v1..vn)
    velocity: np.ndarray | None  # the log's own velocity (rad/s), or None
    states: object = None  # rovo.logs.bags.JointStates of a bag, else None

    def repaired(self, log) -> "EstimateInput":
        """The same input with its log repaired (its own velocity dropped where rows were)."""
        velocity = self.velocity if self.velocity is not None and len(log) == len(self.log) else None
        return EstimateInput(log, self.names, velocity, self.states)


def output_is_folder(kwargs: dict) -> bool:
    """Whether ``rovo estimate``'s ``-o`` names a ROS 2 bag folder (:func:`rovo.logs.bag_writer.bag_format`)."""
    from rovo.logs.bag_writer import bag_format
    from rovo.logs.bags import is_bag

    log = kwargs.get("log")
    return bag_format(kwargs["output"], log is not None and is_bag(log)) == "folder"


def check_also_written(option: str, path: Path | None, inputs) -> Path | None:
    """An output besides ``-o`` (``--plot``, ``--save-selection``): checked before the work, as ``-o`` is.

    :func:`rovo._util.atomic.check_output_path`: none of ``inputs`` (nor inside
    an input folder), and nothing but a regular file or an absent path.
    """
    if path is None:
        return None
    from rovo._util.atomic import OutputError, check_output_path
    from rovo.cli.common import _files

    try:
        return check_output_path(path, _files(inputs))
    except OutputError as exc:
        fail(f"{option}: {exc}")


def check_plot(plot: Path | None, inputs) -> Path | None:
    """``--plot FILE``: a ``.png``, ``.svg`` or ``.html`` path that is none of the inputs, checked before the work."""
    if plot is None:
        return None
    from rovo.report.plots import check_plot_path

    try:
        check_plot_path(plot)
    except ValueError as exc:
        fail(f"--plot: {exc}" if not str(exc).startswith("--plot") else str(exc))
    return check_also_written("--plot", plot, inputs)


def _bag_joints(path: Path, arm, joints: str | None, topic: str | None):
    """The joints to read of a bag: ``--joints``, else the model's names, else (no model) every joint of its first message."""
    from rovo.logs.bags import bag_joint_names

    if joints is not None:
        names = parse_names(joints, "--joints")
        if arm is not None and len(names) != arm.n_dof:
            fail(f"--joints must name {arm.n_dof} joints (the model's), got {len(names)}: {joints!r}")
        return names
    if arm is not None:
        return arm.joint_names
    return bag_joint_names(path, topic=topic)


def _csv_velocity(path: Path, n: int):
    """A CSV log's own velocity columns (``v1..vn`` or ``<joint>.velocity``), or ``None``."""
    from rovo.logs.log import LogError
    from rovo.logs.csv import read_velocities

    try:
        return read_velocities(path, n)[1]
    except LogError:
        return None


def read_estimate_input(path: Path, arm, topic: str | None, joints: str | None, all_joints=None) -> EstimateInput:
    """The log of ``rovo estimate`` for ``arm`` (``None``: a model-free method; module docstring).

    Raises ``LogError`` and ``ValueError`` as :func:`rovo.logs.readers.read_any` does.
    """
    from rovo.cli.arms import read_input
    from rovo.logs.bags import is_bag, read_joint_states
    from rovo.logs.readers import log_joint_names, read_any

    if is_bag(path):
        names = _bag_joints(path, arm, joints, topic)
        states = read_joint_states(path, names, n_dof=None if names else arm.n_dof, topic=topic)
        return EstimateInput(states.log, states.names, states.velocity, states)
    if arm is None:
        if joints is not None:
            fail("--joints names a bag's joints; a CSV log's columns are numbered (q1..qn)")
        data = read_any(path, log_joint_names(path), topic=topic)
    else:
        data = read_input(path, arm, topic, joints, all_joints)
    names = None if arm is None or arm.joint_names is None else tuple(arm.joint_names)
    return EstimateInput(data, names, _csv_velocity(path, data.n_dof))


def _write_bag(output: Path, kind: str, source: EstimateInput, t, v, topic: str | None) -> str:
    from rovo.logs.bag_writer import estimated_topic, write_estimate_bag

    states = source.states
    if states is None:
        fail(f"-o {output}: a bag of estimates takes its stamps and joint names from a bag log, and this log is a "
             "CSV file: write a CSV (-o OUT.csv)")
    topic = topic or estimated_topic(states.topic)
    write_estimate_bag(output, t, v, t0_ns=int(states.stamps[0]), names=source.names, q=source.log.q,
                       tau=source.log.tau, topic=topic, kind=kind, storage=states.storage)
    return topic


def write_estimate(output: Path, source: EstimateInput, v, extra: dict | None = None, topic: str | None = None) -> str:
    """Write the estimate ``v`` of ``source`` as CSV or as a bag by the name of ``output``; what was written, in words.

    A bag holds the velocity estimate only; ``extra`` columns (parameter
    estimates) go to a CSV file.
    """
    from rovo.logs.bag_writer import bag_format
    from rovo.logs.csv import write_velocities

    log = source.log
    kind = bag_format(output, source.states is not None)
    if kind is None:
        if topic is not None:
            fail("--estimated-topic names the topic of a bag output: give -o OUT.bag, .db3, .mcap or a folder")
        write_velocities(output, log.t, v, extra=extra, names=source.names)
        return f"{len(log.t)} estimates to {output}"
    if extra:
        fail(f"-o {output}: a bag holds the velocity estimate; the parameter estimates "
             f"({', '.join(extra)}) need a CSV output (-o OUT.csv)")
    written = _write_bag(output, kind, source, log.t, v, topic)
    return f"{len(log.t)} estimates to {output} (topic {written}, sensor_msgs/JointState velocity)"


def draw_estimate(plot: Path, source: EstimateInput, v, method: str, selection=None) -> None:
    """``--plot``: draw the estimate and say where, and what the picture shows."""
    from rovo.report.estimate_plot import plot_estimate

    log = source.log
    ranking = None
    if selection is not None:
        ranking = [(c.name, list(c.ranking), c.method, c.resolution) for c in selection.choices]
        method = [f"auto: {c.method}" for c in selection.choices]
    plot_estimate(plot, log.t, log.q, v, names=source.names, method=method, log_velocity=source.velocity,
                  ranking=ranking)
    shows = ["per joint the estimate against the plain difference of the positions"]
    if source.velocity is not None:
        shows.append("the log's own velocity")
    shows.append("a zoom on the joint's fastest motion")
    if ranking:
        shows.append("and the ranking auto chose from (estimated RMS error per method and joint)")
    console.print(f"plot: {plot}: {', '.join(shows)}", highlight=False, markup=False)
