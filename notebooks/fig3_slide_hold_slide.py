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
# # Figure 3: slide-hold-slide, s/p vs time
#
# *Paper (Fig. 3)*: outside the stick-slip regime, a slide-hold-slide test shows a peak in s/p on
# re-sliding after each hold, in qualitative agreement with sheared granular layers and rate-and-
# state friction. We use **`table1-rho`** at 8 MPa: Table 1 as printed (stable sliding, docs/model.md
# §9) plus the relocation rate ρ = 1e-9 of eq (A10), the one declared addition. With ρ = 0 the
# plastic rate vanishes in a hold, both terms of eq (9) vanish, χ is frozen and nothing heals
# (docs/reproduction.md, "Figures 2 and 3"). The paper draws strain on the x axis; a hold adds no
# strain, so we draw time to let the holds show. Caveats printed in the claim table: the healing
# is 30–50× weaker than lab glass beads, it comes with a large relaxation, and the layer dilates
# in the hold where labs see compaction. Each prediction carries its base rate over the box round
# the whole preset (docs/reproduction.md, Fig 2); at 0.9 or more it is implied and not counted.

# %%
from IPython.display import display

import stzlab
from stzlab import paper, plot
from stzlab.paper import reproduce

# %% tags=["parameters"]
quick = False  # True: short runs, fewer pressures (CI; set by `stzlab reproduce --quick`)
figures_dir = None  # directory for the PNG figures (set by `stzlab reproduce`)
preset = "table1-rho"  # Table 1 + rho 1e-9 (eq A10): stable sliding
pressure = None  # normal stress [MPa]; None: 8 MPa
holds = None  # hold times [s]; None: 3, 10, 30, 100 (quick: 3, 30)
slide = None  # slide duration before and after each hold [s]; None: 150 (quick: 120)
velocity = 5.0  # load-point velocity while sliding [µm/s]

# %%
cfg = paper.settings("slide_hold_slide", quick, holds=holds, slide=slide)
p = pressure or cfg["pressures"][0]
run = paper.slide_hold(preset, p, cfg["holds"], cfg["slide"], velocity, cfg["dt"], figure="fig3")
heal = paper.healing(run, cfg["holds"], cfg["slide"])
print(
    f"stzlab {stzlab.__version__}; preset {preset}; p = {p:g} MPa; holds {cfg['holds']} s, slides {cfg['slide']:g} s at {velocity:g} µm/s"
)
print(paper.describe_ingredients("fig3"))
display(heal)

# %%
t = run.table.time.to_numpy()
fig, axes = plot.subplots(1, 2, width=6.0, height=4.2)
ax = plot.friction_strain(
    t,
    run.table.mu,
    ax=axes[0][0],
    label=f"STZ model ({preset}, {p:g} MPa)",
    title="Fig. 3: slide-hold-slide",
    marks={f"hold {h:g} s": x for h, x in zip(heal.hold, heal.t_hold)},
)
ax.set_xlabel("time [s]")
late_mu = run.table.mu[t > cfg["slide"] / 2]
ax.set_ylim(late_mu.min() - 0.01, late_mu.max() + 0.01)
zoom = axes[0][1]  # the healing peaks, 1e-4 of s/p, are invisible at the relaxation's scale
for h, t0, before in zip(heal.hold, heal.t_hold, heal.mu_before):
    w = (t > t0 + h) & (t < t0 + h + 40.0)
    zoom.plot(t[w] - t0 - h, run.table.mu.to_numpy()[w] - before, label=f"after the {h:g} s hold")
zoom.axhline(0.0, color="0.5", lw=0.8)
zoom.axhline(paper.HEALING_RESOLUTION, color="0.5", ls=":", lw=1, label="lab friction resolution")
zoom.set_ylim(-3 * paper.HEALING_RESOLUTION, 1.5 * max(heal.healing.max(), paper.HEALING_RESOLUTION))
zoom.set_xlabel("time since re-sliding [s]")
zoom.set_ylabel("s/p minus s/p before the hold [–]")
zoom.set_title("healing peaks")
zoom.legend(fontsize=8)
plot.save_to(fig, figures_dir, "fig3_slide_hold_slide")

# %% [markdown]
# ## Claims
#
# Each row: the paper's claim, the stated value and our tolerance, the value measured in this run,
# and the verdict. Healing Δμ: peak friction on re-sliding minus the friction before the hold.

# %%
claims = paper.slide_hold_claims("3", run, heal)
values = {f"healing_{h:g}s": v for h, v in zip(heal.hold, heal.healing)}
values.update({f"relaxation_{h:g}s": v for h, v in zip(heal.hold, heal.relaxation)})
values.update({f"hold_dilation_{h:g}s_um": v for h, v in zip(heal.hold, heal.hold_dilation)})
reproduce.show_claims(
    claims, "Fig. 3", {**values, "healing_per_decade": paper.healing_rate(heal), "rho": run.params.rho}
)
