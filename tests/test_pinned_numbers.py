"""Numbers pinned across rovo's re-layout by layer: the same code paths must give them to the last digits.

The values were printed by the version before the packages were laid out by
layer (``rovo.experiments.get(name).run((0,), quick=True)`` and
``rovo.select_estimator`` on the log below) and are compared at rtol 1e-12:
a change of layout moves code, not results. A change that does change them
on purpose (a corrected model, a new default) updates them and says why in
its commit.
"""

from __future__ import annotations

import numpy as np
import pytest

import rovo
from rovo.logs.artefacts import add_logging_artefacts
from rovo.studies import get
from rovo.studies.excitation import synthesize_logs

PINNED_STUDIES = {
    ("tracking", "computed-torque"): {"pos_err_mean_deg": [0.6150466866672286, 0.3430973468337484],
                                      "chatter_nm": [6.242228648492111, 1.674269261502622]},
    ("tracking", "observer"): {"pos_err_mean_deg": [0.01627648651016337, 0.015040409490553247],
                               "chatter_nm": [5.343518080719932, 1.6396656660311686],
                               "vel_est_rms_deg_s": [0.18973292695293423, 0.16614151502044466]},
    ("pd-step", "filtered-pd"): {"settling_time_s": [0.68, 0.86],
                                 "pos_err_mean_deg": [0.028214344993314107, 0.07861367995836864]},
    ("pd-step", "observer-pd"): {"settling_time_s": [0.524, 0.468],
                                 "chatter_nm": [8.536003989220621, 4.907701470353626]},
}


@pytest.mark.parametrize("study", ["tracking", "pd-step"])
def test_the_quick_thesis_studies_give_their_pinned_numbers(study):
    methods = get(study).run((0,), quick=True).to_json()["methods"]
    for (name, method), metrics in PINNED_STUDIES.items():
        if name == study:
            for metric, expected in metrics.items():
                np.testing.assert_allclose(methods[method][metric], expected, rtol=1e-12, atol=0, err_msg=f"{method} {metric}")


def test_auto_chooses_and_reports_its_pinned_numbers():
    model = rovo.models.load("puma560-2dof")
    (rec,) = synthesize_logs(model, n_logs=1, duration=4.0, rate=250.0, seed=1)
    log = add_logging_artefacts(rec.log, 100).log
    selection = rovo.select_estimator(model, log, methods=["filtered-difference", "kalman-ca", "observer"], n_trials=4)
    assert selection.methods == ["observer", "observer"]
    np.testing.assert_allclose(selection.rms, [0.01649939438736024, 0.024779310205378987], rtol=1e-12, atol=0)
    np.testing.assert_allclose(selection.rms_bound, [0.04321536556366831, 0.08418339078840043], rtol=1e-12, atol=0)
    v = selection.estimate(log)
    np.testing.assert_allclose([np.sum(v), np.sum(np.abs(v))], [45.523115426643386, 1114.5603263326652], rtol=1e-12, atol=0)
