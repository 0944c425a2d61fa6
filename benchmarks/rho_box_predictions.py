"""Fig 2's claims over a box of the relocation rate rho (x/÷2 round table1-rho's 1e-9, 16
log-spaced values, Table 1 otherwise): how many of the box's sets pass each claim, the share a
base rate over rho's box would give. Prints one line per claim (about 20 s).

    python3 benchmarks/rho_box_predictions.py
"""

import numpy as np

from stzlab import paper


def main(n=16, lo=5e-10, hi=2e-9):
    cfg = paper.settings("velocity_step", False)
    rhos = np.exp(np.log(lo) + (np.arange(n) + 0.5) / n * (np.log(hi) - np.log(lo)))
    passes = {}
    for rho in rhos:
        run = paper.velocity_step(
            "table1-rho", 8.0, cfg["velocities"], cfg["durations"], cfg["dt"], {"rho": float(rho)}, figure="fig2"
        )
        steps = paper.velocity_step_measures(run, cfg["velocities"], cfg["durations"])
        for c in paper.velocity_step_claims("2", run, steps, paper.rsf_mapping(run, cfg["velocities"][0])):
            if c.counts or c.role == "target":
                passes.setdefault(f"{c.role}: {c.claim}", []).append(c.verdict == "pass")
    for claim, ok in passes.items():
        print(f"{sum(ok)} of {len(ok)} rho in [{lo:g}, {hi:g}] pass  {claim}")


if __name__ == "__main__":
    main()
