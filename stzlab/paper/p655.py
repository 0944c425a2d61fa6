"""The p655 real-data report: read and reduce the bundled Penn State record, fit its
velocity steps with rate-and-state, and run the STZ model through the same loading.
"""

import math

import numpy as np
import pandas as pd

from .. import units
from ..data import read, reduce
from ..fitting import rsf as fit
from ..fitting.rsf_steps import RATE_RATIO_BAND, rate_dependence_ratio
from ..integrate import simulate
from ..model import mapping
from ..model.presets import load_params
from .claims import FAIL, Claim, verdict
from .measures import catalogue
from .protocols import Run, repository_path, resolve_preset, steady_start

P655_PAIRS = ((2.2, 22.0), (23.0, 232.0))  # nominal velocity steps of p655 [µm/s] (benchmarks/p655_rsf_fits.py)


P655_STIFFNESS = 1.6e-3  # apparatus stiffness [1/µm] (benchmarks/p655_rsf_fits.py, k fixed)


def p655_fit_table(data=None, recipe=None, quick=False):
    """Every p655 velocity step fitted with the aging and slip laws, k fixed at
    P655_STIFFNESS and fitted: one row per fit (a, b, Dc [µm], k [1/µm] with standard errors,
    rms residual over the pre-step noise). None in quick mode (it takes ~30 s)."""
    if quick:
        return None
    data = data or repository_path("data", "p655", "p655intact100l")
    recipe = recipe or repository_path("data", "p655", "p655_recipe.toml")
    table = reduce.apply(read(data), reduce.load_recipe(recipe))
    rows = []
    for info, res in fit.fit_step_catalogue(
        table, P655_PAIRS, laws=("aging", "slip"), stiffnesses=(P655_STIFFNESS, None)
    ):
        p = res.to_json()["params"]
        v1, v2 = info["velocities"][:2]
        rows.append(
            {
                "normal_stress [MPa]": round(info.get("normal_stress", math.nan), 1),
                "step [µm/s]": f"{v1:.3g}→{v2:.3g}",
                "law": info["law"],
                "k mode": "fitted" if info["k"] == "fitted" else "fixed",
                **{f"{n}": p[n]["value"] for n in ("a", "b", "Dc", "k")},
                **{f"{n} stderr": p[n]["stderr"] for n in ("a", "b", "Dc", "k")},
                "rms/noise": math.sqrt(res.chisqr / res.ndata) / info["noise"],
                "success": res.success,
            }
        )
    return pd.DataFrame(rows)


def p655_report(preset=None, data=None, recipe=None, quick=False, max_windows=None, law="aging"):
    """p655: read + reduce, RSF fits of its velocity steps, STZ under the same loading.

    The record is reduced with its recipe, every velocity step 2.2 -> 22 and 23 -> 232 µm/s
    is fitted with the ``law`` (k fixed at P655_STIFFNESS; quick: the first step only), and
    for each step the STZ model (``preset``) runs through the window's load-point history
    at its normal stress, starting from its steady state at the first velocity. Returns
    {"log": [lines], "claims": [Claim], "values": {...}, "fits": DataFrame or None,
    "windows": [dict(info, rsf=curve DataFrame, stz=Run)]}.
    """
    log, values = [], {}
    data = data or repository_path("data", "p655", "p655intact100l")
    recipe = recipe or repository_path("data", "p655", "p655_recipe.toml")
    table = reduce.apply(read(data), reduce.load_recipe(recipe))
    log.append(f"{data}: {len(table)} rows, reduced with {recipe}")
    pairs = P655_PAIRS[:1] if quick else P655_PAIRS
    fits = fit.fit_step_catalogue(table, pairs, laws=(law,), stiffnesses=(P655_STIFFNESS,))
    n = max_windows if max_windows is not None else (1 if quick else len(fits))
    preset = resolve_preset(preset)
    rows, windows = [], []
    for info, res in fits[:n]:
        row, window = _step_with_stz(info, res, preset, law, log)
        rows.append(row)
        windows.append(window)
    fits_df = pd.DataFrame(rows)
    claims = _claims(fits_df, law, preset)
    if len(fits_df):
        values = {"a_minus_b_first": float(fits_df.a_minus_b.iloc[0]), "n_fits": float(len(fits_df))}
    return {"log": log, "claims": claims, "values": values, "fits": fits_df, "windows": windows}


def _step_with_stz(info, res, preset, law, log):
    """(table row, window dict) of one fitted step: the RSF fit beside the STZ model run
    through the step window's load-point history from its steady state, and the model's
    (A - B)/p at the second velocity (eq 12); a line per step appended to ``log``."""
    w = res.details.windows[0]
    p_pa = units.mpa_to_pa(info["normal_stress"])
    v = [units.um_per_s_to_m_per_s(x) for x in w.velocities]
    params = steady_start(load_params(preset), p_pa, v[0])
    sim = simulate(params, w.loading(info["normal_stress"]), dt=max(0.05, float(np.median(np.diff(w.t)))))
    tab = sim.table()
    tab["time"] = tab["time"] + w.t[0]
    cat, summary = catalogue(sim, tab) if sim.ok else (pd.DataFrame(), {})
    stz_run = Run(preset, info["normal_stress"], sim, tab, cat, summary)
    stz_amb = math.nan
    try:
        stz_amb = mapping.stz_to_rsf(params, p_pa, v[1]).A_minus_B / p_pa
    except ValueError as exc:
        log.append(f"STZ->RSF mapping at {info['normal_stress']:.1f} MPa: {exc}")
    label = f"{info['normal_stress']:.0f} MPa, {w.velocities[0]:.3g}→{w.velocities[1]:.3g} µm/s"
    row = {
        "window": label,
        "t_step": info["t_step"],
        "law": law,
        "a": res.values["a"],
        "b": res.values["b"],
        "a_minus_b": res.values["a"] - res.values["b"],
        "Dc_um": res.values["Dc"],
        "success": res.success,
        "stz_ok": sim.ok,
        "stz_events": len(cat),
        "stz_A_minus_B_over_p": stz_amb,
    }
    log.append(
        f"{label}: RSF a-b = {row['a_minus_b']:.3g}; STZ ({preset}) {'ok' if sim.ok else sim.message}, "
        f"{len(cat)} slip events, (A-B)/p = {stz_amb:.3g}"
    )
    return row, {"label": label, "rsf": res.curves()[0], "stz": stz_run, "info": info}


def _claims(fits_df, law, preset):
    """The p655 claims: the fits converge, their a, b, Dc lie in the usual lab ranges, and the
    STZ model's (A - B)/p matches the fitted a - b within RATE_RATIO_BAND."""
    if not len(fits_df):
        return [Claim("p655", "p655", "velocity steps found and fitted", "≥ 1 step", "0 steps", FAIL)]
    in_ranges = (fits_df.a.between(0.003, 0.01) & fits_df.b.between(0.003, 0.01) & fits_df.Dc_um.between(1, 100)).all()
    checks = [
        rate_dependence_ratio(r.stz_A_minus_B_over_p, r.a_minus_b)
        for r in fits_df.itertuples()
        if math.isfinite(r.stz_A_minus_B_over_p) and r.a_minus_b != 0
    ]
    ratios = [c.ratio for c in checks]
    lo, hi = RATE_RATIO_BAND
    measured = "; ".join(
        f"{r.window}: data {r.a_minus_b:+.3g}, STZ {r.stz_A_minus_B_over_p:+.3g}" for r in fits_df.itertuples()
    ) + (f" (ratios {', '.join(f'{q:.3g}' for q in ratios)})" if ratios else "")
    return [
        Claim(
            "p655",
            f"p655, {law} law",
            "RSF fits of the velocity steps converge",
            "every fit succeeds",
            f"{int(fits_df.success.sum())}/{len(fits_df)}",
            verdict(bool(fits_df.success.all())),
        ),
        Claim(
            "p655",
            f"p655, {law} law",
            "fitted a, b, Dc in the usual lab ranges",
            "a, b in 0.003-0.01, Dc in 1-100 µm",
            "; ".join(f"{r.window}: a {r.a:.3g}, b {r.b:.3g}, Dc {r.Dc_um:.3g} µm" for r in fits_df.itertuples()),
            verdict(bool(in_ranges)),
        ),
        Claim(
            "p655",
            f"STZ ({preset}) vs data",
            "STZ steady-state rate dependence matches the data's",
            f"(A-B)/p (eq 12) / fitted a-b in [{lo:g}, {hi:g}] (same sign, within a factor {hi:g})",
            measured,
            verdict(all(c.within_band for c in checks) if checks else None),
        ),
    ]
