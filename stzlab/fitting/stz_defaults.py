"""The STZ fit's documented defaults, in one place and light to import (the command-line
help reads them; README and docs/rsf.md §6 print the same list, a test compares them).

The default varied set is Table 1's B class plus r0 (the misprint candidate, docs/model.md
§9), less the parameters the stacked cycle cannot separate from another (|correlation| >
``stz_search.CORREL_LIMIT`` on synthetic records from a known set): those are fixed at the
start's value, and :data:`FIXED_BY_DEFAULT` says why. A record's thickness drop sets eq
(18)'s h1 after the fit (``fitting.stz.h1_of``).
"""

#: THE default varied parameters (with mu1 and mu2 both varied, mu1 is varied as mu1 - mu2:
#: ``fitting.stz_objective.MU_LOW``)
DEFAULT_VARY = ("mu1", "mu2", "G0", "r0")
#: how a default parameter is varied, when not as itself
REPARAMETRIZED = {"mu1": "varied as mu1 - mu2, the lower branch of eq (3): mu1 and mu2 correlate by more than 0.95"}
#: Table 1 "B" parameters left at the start's value by default, and why
FIXED_BY_DEFAULT = {
    "B": "correlates by more than 0.95 with mu1, G0 and r0 on the stacked cycle "
    "(benchmarks/fit_stz_benchmark.py); a record's thickness drop sets h1 instead",
    "r": "Table 1's P class (not freely adjusted); it enters eq (6) only through G0/(1 + r) and "
    "G1/(1 + r), and G0 is varied (no correlation of r was measured)",
}
#: the start of ``fit stz`` and ``stzlab report`` (a preset name, ``stzlab.presets``)
DEFAULT_START = "table1"
#: fewest residuals per varied parameter for standard errors that mean something (fewer
#: residuals than parameters: the fit is refused)
RESIDUALS_PER_PARAMETER = 3
#: model runs of a whole fit (``--max-nfev``): its global and local stages share them. The
#: default fits of reports/fit_stz_benchmark.md took 82-221 (docs/rsf.md §6)
DEFAULT_MAX_NFEV = 400
#: most of the budget the global stage integrates (its 48 Sobol sets and the start, fewer
#: when the budget is small); the local least-squares starts share the rest in turn
GLOBAL_SHARE = 0.25
#: the objectives of ``fitting.stz``, the default first
OBJECTIVES = ("waveform", "events", "pointwise", "both")


def budget_text():
    """How ``--max-nfev`` is split: the text ``--help`` gives (docs/rsf.md §6 says the same; no
    '%': argparse formats help strings)."""
    return (
        f"model runs of the whole fit (default {DEFAULT_MAX_NFEV}): the global stage integrates at most "
        f"N/{1 / GLOBAL_SHARE:g} of them, the local least-squares starts (Jacobian runs included) and the "
        "pointwise stage share the rest in turn; the stability screen runs no model, and the runs "
        "checking the best set afterwards (up to 5) and --emcee's are not counted; a joint fit of several loadings "
        "counts a trial set once and runs it at every segment. A fit that does not converge within it is an error (exit 2)"
    )


def default_vary_text():
    """The one text README, docs/rsf.md §6 and ``--help`` give for the default varied set."""
    notes = [f"{n} {how}" for n, how in REPARAMETRIZED.items()]
    notes += [f"{n} fixed at the start's value: {why}" for n, why in FIXED_BY_DEFAULT.items()]
    return ",".join(DEFAULT_VARY) + (f" ({'; '.join(notes)})" if notes else "")
