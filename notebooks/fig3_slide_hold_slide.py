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
# # Figure 3: slide-hold-slide, s/p vs accumulated shear strain
#
# *Paper (Fig. 3)*: outside the stick-slip regime, a slide-hold-slide test shows a peak in s/p on
# re-sliding after each hold, in qualitative agreement with sheared granular layers and rate-and-
# state friction. We use **Table 1 as printed** at 8 MPa (stable sliding, docs/model.md §9).

# %%
from IPython.display import display

import stzlab
from stzlab import paper, plot
from stzlab.paper import reproduce

# %% tags=["parameters"]
quick = False  # True: short runs, fewer pressures (CI; set by `stzlab reproduce --quick`)
figures_dir = None  # directory for the PNG figures (set by `stzlab reproduce`)
preset = "table1"  # stable sliding (docs/model.md §9)
pressure = None  # normal stress [MPa]; None: 8 MPa
holds = None  # hold times [s]; None: 3, 10, 30, 100 (quick: 3, 30)
slide = None  # slide duration before and after each hold [s]; None: 150 (quick: 120)
velocity = 5.0  # load-point velocity while sliding [µm/s]

# %%
cfg = paper.settings("slide_hold_slide", quick, holds=holds, slide=slide)
p = pressure or cfg["pressures"][0]
run = paper.slide_hold(preset, p, cfg["holds"], cfg["slide"], velocity, cfg["dt"], figure="fig3")
heal = paper.healing(run, cfg["holds"], cfg["slide"])
print(f"stzlab {stzlab.__version__}; preset {preset}; p = {p:g} MPa; holds {cfg['holds']} s, slides {cfg['slide']:g} s at {velocity:g} µm/s")
print(paper.describe_ingredients("fig3"))
display(heal)

# %%
strain = paper.shear_strain(run)
fig, axes = plot.subplots(1, 1, width=7.0, height=4.2)
ax = plot.friction_strain(strain, run.table.mu, ax=axes[0][0], label=f"STZ model ({preset}, {p:g} MPa)",
                          title="Fig. 3: slide-hold-slide",
                          marks={f"hold {h:g} s": x for h, x in zip(heal.hold, heal.strain_at_hold)})
ax.set_ylim(run.table.mu[strain > 0.5].min() - 0.01, run.table.mu[strain > 0.5].max() + 0.01)
plot.save_to(fig, figures_dir, "fig3_slide_hold_slide")

# %% [markdown]
# ## Claims
#
# Each row: the paper's claim, the stated value and our tolerance, the value measured in this run,
# and the verdict. Healing Δμ: peak friction on re-sliding minus the friction before the hold.

# %%
claims = paper.slide_hold_claims("3", run, heal)
reproduce.show_claims(claims, "Fig. 3", {f"healing_{h:g}s": v for h, v in zip(heal.hold, heal.healing)})
