"""The box log of ``table1-rho``: Figs 2 and 3's claims over independent sets round the preset.

``table1-rho`` is Table 1 plus the relocation rate rho, set on one target: eq (11)'s A/p at
8 MPa and 5 µm/s within 0.003-0.01, the range of lab rate-and-state a that the p655 report
screens its fits against (``stzlab.paper.base_rates.DIRECT_EFFECT_BAND``). A prediction of
Figs 2-3 is a test only if sets that meet that target could fail it. A box over rho alone
cannot say: Fig 2's steady-state claims are properties of Table 1's other parameters, which rho
does not move (every rho of its plausible range passes them). So the box is the neighbourhood
of the whole preset, declared before the run:

- rho log-uniform over its plausible range 1e-10 to 3e-9 (``stzlab params``);
- every other parameter of ``stzlab.model.ranges.PARAMETER_RANGES`` a factor 2 either side of
  table1-rho's value, log-uniform, clipped to its range (the neighbourhood of
  ``reports/calibration/neighbourhood_log.jsonl.gz``, there over r0 and p1), except that the
  two quantities the model's domain bounds are sampled in place of G0 and mu1, a factor 2 either
  side of Table 1's: G_inf = G0 - G1 chi4 (> 0, eq (7); 2.75) and mu1 - mu2 (> 0, eq (3); 0.15).
  Drawn independently, G0, G1 and chi4 put 43 % of the sets outside the domain and the survivors
  far from the preset (G_inf median 8.9 against 2.75); G0 and mu1 then follow from the others;
- scrambled Sobol points (seed 0), each set run with Fig 2's and Fig 3's full protocols
  (``paper.settings``, recorded in the header with the claims' thresholds) and claim functions.

Each line logs the set's parameter values, its eq (11) A/p and each claim's verdict; a set
whose run fails is logged with the error and left out of every base rate. ``stzlab.paper.base_rates``
reads the log: a claim's base rate is the share of the target-meeting sets that pass it.

    python3 benchmarks/table1_rho_box.py [--n 4096] [--out FILE]   # 4096 sets: 3-4 min on one core
"""

import argparse
import gzip
import json
import pathlib
import time

import numpy as np
from scipy.stats import qmc

import stzlab
from stzlab import paper
from stzlab.model.presets import load_params
from stzlab.model.ranges import PARAMETER_RANGES
from stzlab.paper import base_rates, transient_claims

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "reports" / "calibration" / base_rates.BOX_LOGS["table1-rho"]
PRESET = "table1-rho"
RHO_RANGE = (1e-10, 3e-9)  # rho's plausible range (stzlab.model.params)
FACTOR = 2.0  # the other parameters: x/÷ this, clipped to PARAMETER_RANGES
SEED = 0
NORMAL_STRESS = 8.0  # MPa: Figs 2 and 3's runs


#: the quantities sampled in place of G0 and mu1: {name: (replaced parameter, its value from x)}
DOMAIN = {
    "G_inf": ("G0", lambda x: x["G_inf"] + x["G1"] * x["chi4"]),  # G0 - G1 chi4 > 0 (eq (7))
    "mu_gap": ("mu1", lambda x: x["mu2"] + x["mu_gap"]),  # mu1 - mu2 > 0 (eq (3))
}


def box(preset=PRESET):
    """{name: (lo, hi)} of the box (all sampled log-uniformly): rho over RHO_RANGE; G_inf and
    mu_gap x/÷FACTOR of the preset's; each other PARAMETER_RANGES parameter x/÷FACTOR of the
    preset's value clipped to its range."""
    p = load_params(preset)
    centre = {"G_inf": p.G0 - p.G1 * p.chi4, "mu_gap": p.mu1 - p.mu2}
    out = {"rho": RHO_RANGE, **{k: (v / FACTOR, v * FACTOR) for k, v in centre.items()}}
    replaced = {name for name, _ in DOMAIN.values()}
    for name, (lo, hi, _) in PARAMETER_RANGES.items():
        if name not in replaced:
            v = getattr(p, name)
            out[name] = (max(lo, v / FACTOR), min(hi, v * FACTOR))
    return out


def sets(n, bounds, seed=SEED):
    """n scrambled Sobol points of ``bounds``, log-uniform, as parameter overrides [{name: value}]
    (G_inf and mu_gap turned into G0 and mu1)."""
    names = sorted(bounds)
    u = qmc.Sobol(len(names), scramble=True, seed=seed).random(n)
    lo = np.log([bounds[k][0] for k in names])
    hi = np.log([bounds[k][1] for k in names])
    out = []
    for row in u:
        x = {k: float(v) for k, v in zip(names, np.exp(lo + row * (hi - lo)))}
        for name, value in DOMAIN.values():
            x[name] = float(value(x))
        out.append({k: v for k, v in x.items() if k not in DOMAIN})
    return out


def protocol():
    """What the logged verdicts depend on besides the set: the scenes' full settings and the
    claims' thresholds (the header's ``protocol``)."""
    return {
        "velocity_step": paper.settings("velocity_step", False),
        "slide_hold_slide": paper.settings("slide_hold_slide", False),
        "velocity": paper.VELOCITY,
        "normal_stress": NORMAL_STRESS,
        "direct_effect_band": base_rates.DIRECT_EFFECT_BAND,
        "steady_resolution": transient_claims.STEADY_RESOLUTION,
        "healing_resolution": transient_claims.HEALING_RESOLUTION,
        "stzlab": stzlab.__version__,
    }


def claims_of(x):
    """({claim: verdict} of Figs 2 and 3 for the set x over the preset (rows with a verdict;
    the information rows have none), eq (11) A/p at 8 MPa and 5 µm/s)."""
    step = paper.settings("velocity_step", False)
    run = paper.velocity_step(
        PRESET, NORMAL_STRESS, step["velocities"], step["durations"], step["dt"], x, figure="fig2"
    )
    measures = paper.velocity_step_measures(run, step["velocities"], step["durations"])
    mapping = paper.rsf_mapping(run, step["velocities"][0])
    claims = paper.velocity_step_claims("2", run, measures, mapping)
    out = {f"fig2: {c.claim}": c.verdict for c in claims if c.verdict != paper.UNTESTED}
    hold = paper.settings("slide_hold_slide", False)
    run3 = paper.slide_hold(
        PRESET, NORMAL_STRESS, hold["holds"], hold["slide"], paper.VELOCITY, hold["dt"], x, figure="fig3"
    )
    heal = paper.healing(run3, hold["holds"], hold["slide"])
    claims = paper.slide_hold_claims("3", run3, heal)
    out.update({f"fig3: {c.claim}": c.verdict for c in claims if c.verdict != paper.UNTESTED})
    return out, mapping["A"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4096, help="Sobol points, a power of 2 (default 4096, the shipped log)")
    ap.add_argument("--out", type=pathlib.Path, default=OUT, help="the log to write (default: the shipped one)")
    args = ap.parse_args(argv)
    bounds = box()
    header = {"kind": "header", "preset": PRESET, "box": bounds, "log_uniform": True, "seed": SEED, "n": args.n}
    header["protocol"] = protocol()
    start, met, failed = time.perf_counter(), 0, 0
    out = args.out.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    part = out.with_name(out.name + ".part")
    with gzip.open(part, "wt", encoding="utf-8") as fh:
        fh.write(json.dumps(header) + "\n")
        for k, x in enumerate(sets(args.n, bounds)):
            line = {"kind": "eval", "phase": base_rates.INDEPENDENT, "x": x}
            try:
                verdicts, a_over_p = claims_of(x)
                line.update(a_over_p=a_over_p, claims=verdicts)
                met += base_rates.meets_direct_effect(a_over_p)
            except Exception as exc:  # a set the solver cannot run: logged, left out of the rates
                line["failed"] = f"{type(exc).__name__}: {exc}"
                failed += 1
            fh.write(json.dumps(line, allow_nan=True) + "\n")
            el = time.perf_counter() - start
            print(f"[{k + 1}/{args.n}] {met} meet the target, {failed} failed, {el:.0f} s", flush=True)
    part.replace(out)
    print(f"wrote {out}: {args.n} sets, {met} meet the target, {failed} failed")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
