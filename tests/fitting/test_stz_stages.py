"""fitting.stz_stages: ``--max-nfev N`` is the model-evaluation budget of the whole fit
(screen, global and local stages), not of each least-squares start. Guards the finding that
a slow-slip fit with a small N ran 6-7 minutes: the model runs are counted where they
happen (``stz_objective.evaluate_model``) and never exceed N. Also the screen's own
progress line (k of n sets screened) instead of "0 evaluations, best chi-square inf"."""

import numpy as np
import pytest

from stzlab.errors import FitError
from stzlab.fitting import stz, stz_defaults, stz_objective, stz_search
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params


@pytest.fixture(scope="module")
def table():
    """60 s of the glass-beads-8mpa set at 8 MPa and 5.81 µm/s, 10 Hz, with noise."""
    tb = simulate(
        load_params("glass-beads-8mpa"), constant_rate(velocity=5.81, normal_stress=8.0, duration=60.0), dt=0.1
    ).table()
    tb["shear_stress"] += np.random.default_rng(2).normal(0, 2e-3, len(tb))
    return tb


@pytest.fixture
def runs(monkeypatch):
    """Counts the fit's model runs: every trial goes through stz_objective.evaluate_model
    (jobs=1 keeps them in this process)."""
    calls = []
    real = stz_objective.evaluate_model

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(stz_objective, "evaluate_model", counted)
    return calls


def _fit(table, n, vary=("mu2", "r0")):
    start = load_params("glass-beads-8mpa")
    start = start.replace(mu2=start.mu2 * 1.03)
    return stz.fit_stz(table, start, list(vary), objective="events", max_nfev=n, jobs=1)


def test_the_model_runs_of_a_fit_never_exceed_max_nfev(table, runs, monkeypatch):
    """N = 9 for two parameters: the global stage integrates a quarter (2 sets, however many
    the screen passes: its default is 48 and the start), the local stage the rest; the fit
    stops unconverged, saying the budget was spent, after at most 9 runs in all."""
    seen = {}
    real = stz_search.global_start

    def spy(*args, **kwargs):
        out = real(*args, **kwargs)
        seen["global"] = len(runs)
        return out

    monkeypatch.setattr(stz_search, "global_start", spy)
    try:
        fit = _fit(table, 9)
    except FitError as exc:  # a budget spent before the local stage: said as unconverged
        assert "--max-nfev" in str(exc)
    else:
        assert not fit.success and "evaluation budget of 9 model runs" in fit.message
        assert fit.nfev <= 9
    assert seen["global"] == int(9 * stz_defaults.GLOBAL_SHARE) == 2
    assert seen["global"] < len(runs) <= 9, len(runs)


def test_the_budget_refuses_runs_past_its_limit():
    budget = stz_objective.Budget(5)
    assert budget.take(3) and budget.take(2) and budget.left == 0 and not budget.cut
    assert not budget.take() and budget.cut and budget.spent == 5


def test_the_screen_says_how_many_sets_it_has_screened():
    """The progress line during the screen counts screened sets, not evaluations (there are
    none yet: the screen predicts stability without running the model)."""
    ticker = stz_search.FitProgress()
    ticker.stage = "screen"
    seen = []

    def mapper(func, tasks):
        seen.append(ticker.line())
        return [func(t) for t in tasks]

    stz_search.screened_candidates(
        load_params("glass-beads-8mpa"), ["mu2", "r0"], 5.81, 8.0, n=64, mapper=mapper, progress=ticker
    )
    total = stz_search.N_LINE + 64
    assert seen[0] == f"[fit stz] screen: 0 of {total} sets screened (stability, no model runs)"
    assert f"{stz_search.SCREEN_CHUNK} of {total} sets screened" in seen[1]
    assert ticker.screened == total and "chi-square" not in ticker.line()
