"""The emcee posterior of a velocity step's primary fit (``stzlab fit rsf --emcee``, the MCRASTA
practice; docs/rsf.md §5): quantiles of a, b, Dc, k and of a − b from the chain."""

import math

import numpy as np

from . import rsf


def step_posterior(route, steps):
    """emcee posterior of the primary route (``stz_search.posterior``, residuals scaled by the
    fit's rms): {name: {median, q16, q84}} with a_minus_b from the chain, and the acceptance."""
    from .stz_search import posterior

    res = route.result
    w, law = res.details.windows, res.details.law
    sigma = math.sqrt(res.redchi)
    pars = res.lmfit.params.copy()
    vary = [n for n, q in pars.items() if q.vary]
    summary, acceptance, out = posterior(lambda pp: rsf.residuals(pp, w, law, sigma=sigma), pars, vary, steps)
    chain = out.flatchain
    amb = chain["a"].to_numpy() - chain["b"].to_numpy()
    q16, q50, q84 = np.percentile(amb, [16, 50, 84])
    summary["a_minus_b"] = {"median": float(q50), "q16": float(q16), "q84": float(q84)}
    summary["acceptance_fraction"] = acceptance
    summary["chain"] = {n: chain[n].to_numpy().tolist() for n in vary if n in ("a", "b", "Dc", "k")}
    return summary
