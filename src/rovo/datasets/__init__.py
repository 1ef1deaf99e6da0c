"""Real arms' logs shipped with rovo: ``load(name)`` gives a :class:`rovo.logs.Log`, ``path(name, part)`` a file.

* ``"staubli-tx40"`` — a Staubli TX40 (6 joints) recorded at 5 kHz for 9 s
  during an identification experiment: motor-side encoder angles and motor
  torques, converted here to the joint side through the arm's transmission
  (reduction ratios, the coupled wrist, the URDF's zero offsets); with its
  URDF and its transmission file (:mod:`rovo.models.transmission`). Licence
  Apache-2.0 (``path("staubli-tx40", "notice")``, which goes with every
  copy).

The benchmark's cases of a dataset (decimated, quantised or with noise
added, split in halves, with their reference velocity) come from
:func:`rovo.datasets.cases.benchmark_cases`.

>>> import rovo.datasets                                           # doctest: +SKIP
>>> log = rovo.datasets.load("staubli-tx40")                       # doctest: +SKIP
>>> urdf = rovo.datasets.path("staubli-tx40", "urdf")              # doctest: +SKIP
"""

from rovo.datasets.catalogue import DATASETS, DatasetError, load, load_motor_side, names, path

__all__ = ["DATASETS", "DatasetError", "load", "load_motor_side", "names", "path"]
