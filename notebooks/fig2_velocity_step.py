# ---
# jupyter:
#   jupytext:
#     cell_metadata_filter: tags
#     notebook_metadata_filter: kernelspec
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Figure 2: velocity step, s/p vs accumulated shear strain
#
# *Paper (Fig. 2)*: outside the stick-slip regime, a velocity step produces an abrupt change of
# s/p followed by a gradual approach to the new steady state, as in rate-and-state friction; A, B
# and L (eqs 11–13) are annotated. The paper does not list the parameters. We use **`table1-rho`**:
# Table 1 as printed (stable sliding at 2–8 MPa, docs/model.md §9, so outside the stick-slip
# regime) plus one declared addition, the relocation rate ρ = 1e-9 of the general orientation
# equation (A10). With ρ = 0 (eq A11) the direct effect is A/p = q e^{1/χ}/(4 ε0 R0) ≈ 5e-8 at
# 8 MPa: zero (docs/reproduction.md, "Figures 2 and 3"). ρ was set so that eq (11)'s A/p at
# 5 µm/s is 0.003, so the direct effect's size is a target (shown, not counted). Each prediction carries
# its base rate: the share of the sets of a box round the whole preset that meet that target and
# pass it (docs/reproduction.md, Fig 2); at 0.9 or more it is implied and not counted. The table
# compares eqs (11)–(13), coefficients per ln v at 5 µm/s, with the step read the same way
# (jump / ln 10).

# %%
from IPython.display import display

import stzlab
from stzlab import paper, plot
from stzlab.paper import reproduce

# %% tags=["parameters"]
quick = False  # True: short runs, fewer pressures (CI; set by `stzlab reproduce --quick`)
figures_dir = None  # directory for the PNG figures (set by `stzlab reproduce`)
preset = "table1-rho"  # Table 1 + rho 1e-9 (eq A10): stable sliding, outside the stick-slip regime
pressure = None  # normal stress [MPa]; None: 8 MPa
velocities = None  # load-point velocities [µm/s]; None: 5, 50, 5
durations = None  # s per velocity; None: 200, 60, 200 (quick: 200, 30, 100; 200 s reach steady state before the step)

# %%
cfg = paper.settings("velocity_step", quick, velocities=velocities, durations=durations)
p = pressure or cfg["pressures"][0]
run = paper.velocity_step(preset, p, cfg["velocities"], cfg["durations"], cfg["dt"], figure="fig2")
steps = paper.velocity_step_measures(run, cfg["velocities"], cfg["durations"])
mapping = paper.rsf_mapping(run, cfg["velocities"][0])
print(
    f"stzlab {stzlab.__version__}; preset {preset}; p = {p:g} MPa; velocities {cfg['velocities']} µm/s for {cfg['durations']} s"
)
print(paper.describe_ingredients("fig2"))
print("STZ->RSF mapping:", mapping)
display(steps)

# %%
strain = paper.shear_strain(run)
note = (
    f"STZ→RSF at {cfg['velocities'][0]:g} µm/s (eqs 11-13, ρ = {run.params.rho:.2g}):\nA/p = {mapping['A']:.3g}\n"
    f"B/p = {mapping['B']:.3g}\nL/h = {mapping['L']:.3g} (strain)"
)
changes = {
    f"v → {v:g} µm/s": paper.shear_strain(run)[run.table.time.searchsorted(t)]
    for v, t in zip(cfg["velocities"][1:], steps.t_step)
}
levels = {
    f"steady state at {v:g} µm/s": m
    for v, m in dict(
        zip(list(steps.v_before) + list(steps.v_after), list(steps.mu_ss_before) + list(steps.mu_ss_after))
    ).items()
}
fig, axes = plot.subplots(1, 1, width=7.5, height=4.4)
ax = plot.friction_strain(
    strain,
    run.table.mu,
    ax=axes[0][0],
    label=f"STZ model ({preset}, {p:g} MPa)",
    title="Fig. 2: velocity step",
    note=note,
    marks=changes,
    levels=levels,
)
ax.set_ylim(run.table.mu[strain > 0.5].min() - 0.005, run.table.mu[strain > 0.5].max() + 0.005)
plot.save_to(fig, figures_dir, "fig2_velocity_step")

# %% [markdown]
# ## Claims
#
# Each row: the paper's claim, the stated value and our tolerance, the value measured in this run,
# and the verdict. mu_ss: algebraic steady state (stzlab.model.steady) at the new velocity.

# %%
claims = paper.velocity_step_claims("2", run, steps, mapping)
transient = paper.step_transient(run, steps.iloc[0])
reproduce.show_claims(
    claims,
    "Fig. 2",
    {
        "direct_effect": steps.mu_direct.iloc[0] - steps.mu_before.iloc[0],
        "mu_end": steps.mu_end.iloc[0],
        "rho": run.params.rho,
        "A_eq11": mapping["A"],
        "B_eq12": mapping["B"],
        "L_eq13": mapping["L"],
        **{f"{k}_measured": v for k, v in transient.items()},
    },
)
