"""Analyses of the thesis's results and of measured data (SPEC 9).

* :mod:`~rovo.logs.noise` — the position-measurement
  noise of Appendix A: separation by a zero-phase 256th-order FIR low-pass,
  the noise σ in a band and over the full band, the ensemble-averaged power
  spectrum and its flatness; :mod:`~rovo.logs.noise_figures` draws its
  figures (Fig. 3.2 (d), (e)).
* :mod:`~rovo.analysis.stability` — Theorems 1–6: gain conditions and
  regions of attraction from the workspace bounds of
  :mod:`~rovo.analysis.bounds`; :mod:`~rovo.analysis.stability_study` evaluates
  them for a model and compares them with the simulated region of
  :mod:`~rovo.studies.region`.
"""

from rovo.logs import noise as noise_characterisation

__all__ = ["noise_characterisation"]
