"""fitting.stz's default set fixes B at the start's value (25): on a synthetic truth with
B = 32 the fit must either recover the identifiable combinations within their σ or say that
the model does not describe the record (``stz_checks.rejection``), never quote σ for a biased set."""

import math

import numpy as np
import pytest


@pytest.mark.slow
def test_a_truth_with_another_b_is_recovered_or_rejected_never_biased_within_its_sigma():
    """glass-beads-8mpa with B = 32 at 8 MPa, 5.81 µm/s, 300 s at 10 Hz, 2 kPa noise, fitted from
    Table 1 with the default set (B fixed at 25). Measured: reduced chi-square 57, rejected;
    mu1 - mu2, mu2, G0 and r0 off the truth by 5 %, 4 %, 6 % and 4 %, hundreds of their σ."""
    from stzlab.fitting.stz import fit_stz
    from stzlab.integrate import simulate
    from stzlab.loading import constant_rate
    from stzlab.model.presets import load_params

    truth = load_params("glass-beads-8mpa").replace(B=32.0)
    assert load_params("table1").B != truth.B
    tb = simulate(truth, constant_rate(velocity=5.81, normal_stress=8.0, duration=300.0), dt=0.1).table()
    tb["shear_stress"] += np.random.default_rng(3).normal(0.0, 2e-3, len(tb))
    fit = fit_stz(tb, load_params("table1"))
    doc = fit.to_json()
    combos = {
        "mu_low": (fit.values["mu1"] - fit.values["mu2"], truth.mu1 - truth.mu2),
        "mu2": (fit.values["mu2"], truth.mu2),
        "G0": (fit.values["G0"], truth.G0),
        "log_r0": (math.log(fit.values["r0"]), math.log(truth.r0)),
    }
    sigma = {n: fit.lmfit.params[n].stderr for n in combos}
    recovered = all(s is not None and abs(v - t) < 2 * s for (v, t), s in zip(combos.values(), sigma.values()))
    if not recovered:
        assert doc["model_rejected"] and doc["stderr_meaningful"] is False, (combos, doc["redchi"])
        assert all(s is None for s in sigma.values())  # the report prints none
        assert doc["doubts"][0].startswith("the model does not describe this record")
