"""Model ingredients of the paper's scenes, and the smallest set each figure needs.

An ingredient is switched to its simplest form at the scene's operating point (the full
model's steady state at 8 MPa and 5 µm/s), so that only the dependence is removed, not
the scale: mu0 constant = mu0(chi_ss) instead of eq (3); G constant = G(chi_ss) instead of
eq (7); xi = 0 instead of eq (10); chi_hat constant = chi_hat(tau gdot) instead of Appendix C;
r = 0 (no machine compliance). ``MINIMAL`` lists, per figure, the ingredients the
ablation (``benchmarks/ingredient_ablation.py`` -> ``reports/ingredient_ablation.md``) found
could be switched off with every claim of the figure that holds with the full model still
holding; :func:`overrides` turns such a set into parameter overrides for the scene's runs.
"""

import math

from .. import units
from ..model import steady, stz
from ..model.chihat import inverse_chihat
from ..model.params import load_params

#: ingredient -> what its simplest form is
INGREDIENTS = {
    "r": "r = 0 (rigid machine) instead of r = k_G/k",
    "xi": "xi = 0 instead of eq (10) (no frictional noise)",
    "chihat": "chi_hat constant = chi_hat(tau gdot) instead of Appendix C",
    "G": "G/p constant = G(chi_ss)/p instead of eq (7)",
    "mu0": "mu0 constant = mu0(chi_ss) instead of eq (3)",
}
#: operating point of the constants [MPa, µm/s]
OPERATING_POINT = (8.0, 5.0)

#: figure -> ingredients switched to their simplest form in its runs (from the ablation report)
MINIMAL = {
    # figs 2-3: r, xi and mu0(chi) give the steady state its rate dependence (B, eq 12), the
    # figures' subject; with them switched off the velocity-step claims hold only trivially (B = 0)
    "fig2": ("chihat", "G"),
    "fig3": ("chihat", "G"),
    "fig4": ("chihat", "G"),  # stick-slip needs r > 0, xi (rate weakening) and mu0(chi)
    "fig5": ("chihat", "G"),
    "fig6": ("chihat", "G"),
    "fig7": ("chihat", "G"),
    "fig8": ("chihat", "G"),
}


def overrides(params, off, operating_point=OPERATING_POINT):
    """Parameter overrides that switch the ingredients ``off`` (names of INGREDIENTS) to
    their simplest form at ``operating_point`` (normal stress [MPa], velocity [µm/s])."""
    unknown = sorted(set(off) - set(INGREDIENTS))
    if unknown:
        raise ValueError(f"unknown ingredient(s) {', '.join(unknown)}; known: {', '.join(INGREDIENTS)}")
    p, v = units.mpa_to_pa(operating_point[0]), units.um_per_s_to_m_per_s(operating_point[1])
    th = stz.pack(params, p, v)
    state = steady.sliding_state(th)
    chi_ss = state[1] if state else params.chi_init
    out = {}
    if "r" in off:
        out["r"] = 0.0
    if "xi" in off:
        out["xi_law"] = "off"
    if "chihat" in off:
        inv, _ = inverse_chihat(math.log(th[stz.TAU] * th[stz.GDOT]), params.chihat0,
                                params.chihat1, params.chihatA, params.A, params.q0)
        out.update(chihat_law="constant", chihat0=1.0 / inv)
    if "G" in off:
        out.update(G_law="constant", G0=float(stz.shear_modulus_ratio(chi_ss, th)[0]))
    if "mu0" in off:
        out.update(mu0_law="constant", mu0=float(stz.flow_stress_mu0(chi_ss, th)[0]))
    return out


def scene_overrides(figure, preset):
    """Overrides for ``figure``'s runs of ``preset``: its MINIMAL ingredient set."""
    return overrides(load_params(preset), MINIMAL.get(figure, ()))


def describe(figure):
    """One line for a notebook: the ingredient set the figure ran with, and what the full model adds."""
    off = MINIMAL.get(figure, ())
    if not off:
        return f"{figure}: full model (every ingredient is needed for at least one of its claims)"
    return (f"{figure}: minimal ingredient set, switched off: " + "; ".join(INGREDIENTS[k] for k in off)
            + ". The full model adds these back without changing the figure's verdicts (reports/ingredient_ablation.md).")
