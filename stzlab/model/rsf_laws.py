"""The state evolution laws of the rate-and-state model, each one entry of ``LAW_TABLE``.

A :class:`Law` holds a law's name, the code the compiled kernels switch on (``th[LAW]``),
its evolution kernel (dpsi/dt and its partials, with psi = ln(v0 theta/Dc)) and its steady
state; :func:`evolution` is the compiled if/elif ladder over the table, built like the
dispatch of models (``integrate/radau/dispatch.py``). ``model.rsf`` re-exports them.
"""

import math
from dataclasses import dataclass

from numba.extending import register_jitable


@register_jitable
def _aging(v, x, psi, dc, v0):
    """Aging (Dieterich): f = (v0/dc) e^-psi - v/dc, and df/dv, df/dpsi."""
    heal = v0 / dc * math.exp(-psi)
    return heal - v / dc, -1.0 / dc, -heal


@register_jitable
def _slip(v, x, psi, dc, v0):
    """Slip (Ruina): f = -(v/dc)(x + psi), and df/dv, df/dpsi."""
    return -(v / dc) * (x + psi), -(x + psi + 1.0) / dc, -v / dc


@register_jitable
def _prz(v, x, psi, dc, v0):
    """Perrin-Rice-Zheng: f = (v0/dc) e^-psi - v^2 e^psi/(4 dc v0), and df/dv, df/dpsi."""
    heal = v0 / dc * math.exp(-psi)
    w = v * math.exp(psi) / (4.0 * dc * v0)
    return heal - v * w, -2.0 * w, -heal - v * w


@dataclass(frozen=True)
class Law:
    """One state evolution law: everything the model knows about it, in one entry.

    Attributes
    ----------
    name : str
        What ``RSFParams.law`` says ('aging', 'slip', 'prz').
    code : float
        Its value in the parameter vector (``th[LAW]``), the compiled kernels' switch.
    evolution : callable
        ``(v, x, psi, dc, v0) -> (f, df/dv, df/dpsi)``, dpsi/dt of one state variable
        (v slip rate [m/s], x = ln(v/v0), psi = ln(v0 theta/dc), dc [m], v0 [m/s]); a
        numba ``register_jitable`` kernel.
    steady_log_theta : float
        ln(v theta_ss/Dc) at steady sliding: 0 (theta_ss = Dc/v) or ln 2 (prz, 2 Dc/v).
    equation : str
        dtheta/dt, for messages and docs.
    """

    name: str
    code: float
    evolution: object
    steady_log_theta: float
    equation: str


#: the evolution laws, name -> Law (codes 0, 1, 2: the order of the compiled ladder)
LAW_TABLE = {
    law.name: law
    for law in (
        Law("aging", 0.0, _aging, 0.0, "dtheta/dt = 1 - v theta/Dc"),
        Law("slip", 1.0, _slip, 0.0, "dtheta/dt = -(v theta/Dc) ln(v theta/Dc)"),
        Law("prz", 2.0, _prz, math.log(2.0), "dtheta/dt = 1 - (v theta/(2 Dc))^2"),
    )
}
LAWS = tuple(LAW_TABLE)
if len({law.code for law in LAW_TABLE.values()}) != len(LAW_TABLE):
    raise ImportError("RSF law codes collide")


def _law_link(code, kernel, otherwise):
    @register_jitable
    def link(law, v, x, psi, dc, v0):
        if law == code:
            return kernel(v, x, psi, dc, v0)
        return otherwise(law, v, x, psi, dc, v0)

    return link


@register_jitable
def _unknown_law(law, v, x, psi, dc, v0):
    return math.nan, math.nan, math.nan  # the solver stops with NONFINITE


def _ladder(table):
    """``if law == code_1: evolution_1 elif ...`` over ``table`` (built like the compiled
    dispatch of models, integrate/radau/dispatch.py), else NaN."""
    chain = _unknown_law
    for law in reversed(table.values()):
        chain = _law_link(law.code, law.evolution, chain)
    return chain


#: dpsi/dt of one state variable and its partials (f, df/dv, df/dpsi) under the law whose
#: code is ``law`` (``th[LAW]``): ``evolution(law, v, x, psi, dc, v0)``, see :class:`Law`
evolution = _ladder(LAW_TABLE)
