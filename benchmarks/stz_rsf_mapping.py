"""Evidence for docs/rsf.md §4: the STZ -> rate-and-state mapping (eqs (11)-(17)).

1. Table over pressure and load-point rate (Table 1 as printed, r = 1): exact A/p, (A-B)/p,
   L (definitions (11)-(13), numerical derivatives) next to the closed forms (14)-(17),
   as ratios closed/exact, marked where they agree within 10 %.
2. The honest check: simulate STZ velocity steps (stable sliding, from the steady state),
   fit them with the rate-and-state spring-slider (aging and slip laws; k fixed at the STZ
   loading stiffness (G/p)/((1+r) h) of eq (6), and fitted), and compare the fitted a, b,
   Dc with the mapped A/p, B/p, h L at the velocity before, after and at the geometric mean.
Writes reports/stz_rsf_mapping.md and .json.
Usage: python benchmarks/stz_rsf_mapping.py [--quick]
"""

import argparse
import math
import pathlib
import time

from stzlab import loading as L
from stzlab import units
from stzlab.data.writers import write_json
from stzlab.fitting import rsf as fit
from stzlab.integrate import simulate
from stzlab.model import mapping
from stzlab.model.presets import load_params

ROOT = pathlib.Path(__file__).resolve().parents[1]
PRESSURES = (1e6, 2e6, 4e6, 8e6)
RATES = (0.5e-6, 5e-6, 50e-6, 500e-6)
STEPS = [(2e6, 5e-6, 15e-6), (4e6, 5e-6, 15e-6), (8e6, 5e-6, 15e-6), (4e6, 5e-6, 6e-6)]


def mapping_table(params):
    rows = []
    for p in PRESSURES:
        for v in RATES:
            m = mapping.stz_to_rsf(params, p, v)
            rows.append(
                dict(
                    p_MPa=p / 1e6,
                    v_um_s=v * 1e6,
                    mu_ss=m.mu_ss,
                    chi_ss=m.chi_ss,
                    a=m.A / p,
                    a14=m.A14 / p,
                    a15=m.A15 / p,
                    a_minus_b=m.A_minus_B / p,
                    a_minus_b16=m.A_minus_B16 / p,
                    L=m.L,
                    Dc_um=m.h * m.L * 1e6,
                    L_fixed_mu=m.L_fixed_mu,
                    L17=m.L17,
                    L17_fixed_mu=m.L17_fixed_mu,
                    L17_T=m.L17_T,
                )
            )
    return rows


def stz_step(params, p, v1, v2, dt=0.05):
    """STZ velocity step v1 -> v2 from the steady state at v1; returns (table, duration)."""
    m1 = mapping.stz_to_rsf(params, p, v1)
    dc = params.h * m1.L
    after = max(8 * dc / v2, 20.0)
    res = simulate(
        params.replace(mu_init=m1.mu_ss, chi_init=m1.chi_ss),
        L.velocity_steps(
            velocities=[units.m_per_s_to_um_per_s(v) for v in (v1, v2)],
            durations=[10.0, after],
            normal_stress=units.pa_to_mpa(p),
        ),
        rtol=1e-10,
        dt=dt,
    )
    res.raise_for_status()
    return res.table(), m1


def honest_check(params, quick=False):
    rows = []
    for p, v1, v2 in STEPS[:2] if quick else STEPS:
        t0 = time.perf_counter()
        table, m1 = stz_step(params, p, v1, v2)
        m2 = mapping.stz_to_rsf(params, p, v2)
        mm = mapping.stz_to_rsf(params, p, math.sqrt(v1 * v2))
        k_stz = float(mapping.stz_spring_stiffness(params, m1.chi_ss)) * 1e-6  # 1/µm
        secant = (m2.mu_ss - m1.mu_ss) / math.log(v2 / v1)
        w = fit.window_from_table(
            table, rows=(0, len(table)), velocities=[v1 * 1e6, v2 * 1e6], source=f"STZ {p / 1e6:g} MPa"
        )
        for law in ("aging", "slip"):
            for k in (k_stz, None):
                pars = fit.make_parameters([w], stiffness=k)
                pars["a"].set(value=1e-4, min=1e-9)  # STZ's direct effect is tiny (Table 1, rho = 0)
                r = fit.fit_rsf([w], law=law, params=pars)
                rows.append(
                    dict(
                        p_MPa=p / 1e6,
                        v1=v1 * 1e6,
                        v2=v2 * 1e6,
                        law=law,
                        k="fixed" if k else "fitted",
                        success=r.success,
                        a=r.values["a"],
                        a_err=r.stderr.get("a"),
                        b=r.values["b"],
                        b_err=r.stderr.get("b"),
                        Dc=r.values["Dc"],
                        Dc_err=r.stderr.get("Dc"),
                        k_fit=r.values["k"],
                        k_stz=k_stz,
                        rms=math.sqrt(r.chisqr / r.ndata),
                        why=r.why_no_uncertainties,
                        fit_a_minus_b=r.values["a"] - r.values["b"],
                        secant_a_minus_b=secant,
                        mapped={
                            name: {"a": mp.A / p, "b": mp.B / p, "Dc": mp.h * mp.L * 1e6}
                            for name, mp in (("v1", m1), ("vm", mm), ("v2", m2))
                        },
                        step=(m2.mu_ss - m1.mu_ss),
                        wall_s=time.perf_counter() - t0,
                    )
                )
                print({k_: v_ for k_, v_ in rows[-1].items() if k_ != "mapped"}, flush=True)
    return rows


def _ok(x, ref, tol=0.1):
    return "✓" if ref != 0 and abs(x / ref - 1) <= tol else ""


def write_report(table, checks, wall):
    g = lambda v: "–" if v is None else f"{v:.3g}"
    lines = [
        "# STZ → rate-and-state mapping (eqs 11–17) and the honest check\n",
        "Made by `benchmarks/stz_rsf_mapping.py` (Table 1 as printed, r = 1, h = 500 µm; "
        f"{wall:.0f} s). Definitions and how eq (13) is evaluated: docs/rsf.md §4.\n",
        "## 1. Exact values and closed forms over pressure and rate\n",
        "a = A/p, a − b = (A − B)/p from eqs (11), (12); L from (13) at fixed plastic rate (strain; "
        "Dc = h L). Closed forms as ratios closed/exact; ✓ = within 10 %. (17)_T is eq (17) with "
        "1 − μ0/μ replaced by T − μ0/μ, i.e. (A9) without T ≈ 1.\n",
        "| p MPa | v µm/s | μ_ss | χ_ss | a (11) | (14)/a | (15)/a | a−b (12) | (16)/(a−b) | L (13) | Dc µm | "
        "(17)/L | (17)_T/L | L fixed μ |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table:
        lines.append(
            f"| {r['p_MPa']:g} | {r['v_um_s']:g} | {r['mu_ss']:.4f} | {r['chi_ss']:.4f} | {r['a']:.3g} | "
            f"{r['a14'] / r['a']:.4f} {_ok(r['a14'], r['a'])} | {r['a15'] / r['a']:.3g} {_ok(r['a15'], r['a'])} | "
            f"{r['a_minus_b']:.3g} | {r['a_minus_b16'] / r['a_minus_b']:.3g} {_ok(r['a_minus_b16'], r['a_minus_b'])} | "
            f"{r['L']:.4g} | {r['Dc_um']:.3g} | {r['L17'] / r['L']:.3g} {_ok(r['L17'], r['L'])} | "
            f"{r['L17_T'] / r['L']:.3g} {_ok(r['L17_T'], r['L'])} | {r['L_fixed_mu']:.3g} |"
        )
    n14 = sum(bool(_ok(r["a14"], r["a"])) for r in table)
    n15 = sum(bool(_ok(r["a15"], r["a"])) for r in table)
    n16 = sum(bool(_ok(r["a_minus_b16"], r["a_minus_b"])) for r in table)
    n17 = sum(bool(_ok(r["L17"], r["L"])) for r in table)
    n17t = sum(bool(_ok(r["L17_T"], r["L"])) for r in table)
    n = len(table)
    lines += [
        "",
        f"Within 10 %: (14) {n14}/{n}, (15) {n15}/{n}, (16) {n16}/{n}, (17) {n17}/{n}, (17)_T {n17t}/{n}.\n",
        "Reading: (14) is exact for the unvibrated model (it is eq (11) with (A11)). (15) assumes "
        "tanh(ε0μ/εZχ) ≈ 1; with Table 1 the steady state sits so close to the yield surface "
        "(T − μ0/μ ~ 1e-8–1e-6 while 1 − μ0/μ ~ 1e-5) that this overestimates a by orders of magnitude. "
        "(17) carries the same T ≈ 1 factor; without it ((17)_T) it tracks L at slow rates. (16) as printed "
        "does not reproduce (12) anywhere in this table. At fixed μ (the Jacobian entry) L is negative: "
        "the fixed-rate reading of eq (13) is the one that gives a positive slip distance.\n",
        "## 2. Honest check: RSF fits of simulated STZ velocity steps\n",
        "STZ from the steady state at v1, step to v2, output every 0.05 s; fit of the whole record with "
        "the RSF spring-slider (k fixed at the STZ loading stiffness (G/p)/((1+r)h) of eq (6), or fitted; "
        "a's lower bound lowered to 1e-9). Mapped values at v1 / √(v1 v2) / v2. rms = fit residual.\n",
        "| p MPa | step µm/s | law | k | a fit | a mapped v1/vm/v2 | b fit | b mapped v1/vm/v2 | b/b(vm) | "
        "Dc fit µm | Dc mapped v1/vm/v2 µm | Dc/Dc(vm) | a−b fit | secant (12) | rms | note |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in checks:
        mp = r["mapped"]
        tri = lambda key, mp=mp: " / ".join(f"{mp[s][key]:.3g}" for s in ("v1", "vm", "v2"))
        pm = lambda v, e: f"{v:.3g} ± {g(e)}"
        lines.append(
            f"| {r['p_MPa']:g} | {r['v1']:g}→{r['v2']:g} | {r['law']} | {r['k']} ({r['k_fit']:.3g}) | "
            f"{pm(r['a'], r['a_err'])} | {tri('a')} | {pm(r['b'], r['b_err'])} | {tri('b')} | "
            f"{r['b'] / mp['vm']['b']:.3f} | {pm(r['Dc'], r['Dc_err'])} | {tri('Dc')} | {r['Dc'] / mp['vm']['Dc']:.3f} | "
            f"{r['fit_a_minus_b']:.3g} | {r['secant_a_minus_b']:.3g} | "
            f"{r['rms']:.2g} | {r['why'] or ''} |"
        )
    lines += [
        "",
        "Reading. The synthetic STZ records have no noise: the stderr above measure how well the RSF "
        "form fits the STZ curve, not a measurement uncertainty; rms is the model-form misfit. "
        "(i) a − b: every fit reproduces the secant (12) of the two steady states (the fits are "
        "well converged). (ii) a: the STZ direct effect of Table 1 is 1e-8–1e-7, far below what a "
        "record sampled every 0.05 s resolves (the direct-effect rise is over within 1e-3 µm of "
        "load-point travel); the fits put a at 1e-6–1e-4, 10–1000x the mapped value, either perfectly "
        "correlated with mu0 or k (reported as singular instead of quoting an error bar) or with a "
        "standard error that only reflects the tiny model-form misfit of noise-free data. a is not "
        "testable this way; only the mapping's prediction a << b is borne out. (iii) b and Dc: for the small "
        "step (5→6 µm/s, where the linearised mapping applies) the slip-law fit with the STZ stiffness "
        "gives b and Dc within about 1 % of the mapped B/p and hL at √(v1 v2); for ×3 steps b falls "
        "between the mapped values at v1 and v2 (B depends strongly on rate) and the slip law keeps "
        "Dc within a few % while the aging law gives Dc ~25 % shorter; a fitted k is poorly constrained "
        "because a is. The mapping (11)–(13) evaluated exactly therefore describes STZ velocity steps; "
        "the closed forms (15)–(17) with T ≈ 1 do not, for Table 1.\n",
    ]
    (ROOT / "reports" / "stz_rsf_mapping.md").write_text("\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="two steps only")
    args = ap.parse_args()
    t0 = time.perf_counter()
    params = load_params("table1")
    table = mapping_table(params)
    checks = honest_check(params, args.quick)
    (ROOT / "reports").mkdir(exist_ok=True)
    write_json({"mapping": table, "checks": checks}, ROOT / "reports" / "stz_rsf_mapping.json")
    write_report(table, checks, time.perf_counter() - t0)


if __name__ == "__main__":
    main()
