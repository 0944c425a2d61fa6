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
# # Figure 5: shear stress vs time at p = 8 MPa, model vs experiment
#
# *Paper (Fig. 5)*: reasonable, imperfect agreement between the glass-bead experiment (crosses,
# shifted in time) and the model at p = 8 MPa. No glass-bead record could be bundled under a
# licence that allows it: set `experiment` to a file `stzlab.data.read` accepts to overlay it.
# Without one, the paper's **stated** experimental values (recurrence 10–20 s, thickness drop ≈ 12
# µm) are drawn as labelled bands — they are stated values, not data.

# %%
import pathlib

import stzlab
from stzlab import paper, plot
from stzlab.paper import reproduce

# %% tags=["parameters"]
quick = False  # True: short runs, fewer pressures (CI; set by `stzlab reproduce --quick`)
figures_dir = None  # directory for the PNG figures (set by `stzlab reproduce`)
preset = None  # None: 'paper-calibrated' when stzlab has it, else 'table1-r0x10'
pressure = 8.0  # normal stress [MPa]
duration = None  # s; None: 200 s (quick: 100 s)
velocity = 5.0  # load-point velocity [µm/s]
experiment = None  # path of an experiment record (any format stzlab.data.read accepts); None: stated bands
recipe = None  # optional stzlab.data.reduce recipe (.toml) for the experiment

# %%
cfg = paper.settings("single", quick, duration=duration)
preset = paper.resolve_preset(preset)
run = paper.stick_slip(preset, [pressure], cfg["duration"], velocity, cfg["dt"], figure="fig5")[float(pressure)]
exp = exp_cat = None
shift = 0.0
if experiment is not None:
    exp = paper.read_experiment(experiment, recipe)
    exp_cat, _ = paper.experiment_catalogue(exp)
    shift = paper.align_time(run.catalogue, exp_cat)
print(f"stzlab {stzlab.__version__}; preset {preset}; p = {pressure:g} MPa; {cfg['duration']:g} s at {velocity:g} µm/s")
print(paper.describe_ingredients(run))
print("experiment:", experiment or "none given: stated values shown as bands, not data")

# %%
lc = paper.late(run.catalogue)
record = paper.record_bands()  # PSU glass-bead record at 8 MPa: catalogued values (data/paper_claims.toml)
fig, axes = plot.subplots(1, 4, width=4.6, height=3.8)
plot.shear_stress_time(
    run,
    ax=axes[0][0],
    experiment=exp,
    shift=shift,
    exp_label=f"experiment {pathlib.Path(experiment).name}" if experiment else "",
)
plot.event_values(
    lc.recurrence.to_numpy(),
    ax=axes[0][1],
    ylabel="recurrence interval [s]",
    title="Fig. 5: recurrence per event",
    band=paper.STATED["recurrence"],
    band_label="paper's stated experiments: 10–20 s (not data)",
    label=f"model ({preset})",
)
plot.event_values(
    lc.thickness_drop.to_numpy(),
    ax=axes[0][2],
    ylabel="thickness drop [µm]",
    title="Fig. 5: thickness drop per event",
    band=paper.STATED["thickness_drop"],
    band_label="paper's stated ≈ 12 µm (±25 %, not data)",
    label=f"model ({preset})",
)
lo, hi, v_record = record["stress_drop"]
at_record = paper.stick_slip(preset, [pressure], cfg["duration"], v_record, cfg["dt"])[float(pressure)]  # full model
plot.event_values(
    paper.late(at_record.catalogue).stress_drop.to_numpy(),
    ax=axes[0][3],
    ylabel="stress drop [MPa]",
    title="Fig. 5: stress drop per event",
    band=(lo, hi),
    band_label=f"PSU glass-bead record, 8 MPa, {v_record:g} µm/s: catalogued values, not data",
    label=f"model ({preset}, {v_record:g} µm/s, the record's)",
)
if exp_cat is not None:
    le = paper.late(exp_cat)
    name = pathlib.Path(experiment).name
    plot.event_values(le.recurrence.to_numpy(), ax=axes[0][1], label=f"experiment {name}", marker="x", color="k")
    plot.event_values(le.thickness_drop.to_numpy(), ax=axes[0][2], label=f"experiment {name}", marker="x", color="k")
    plot.event_values(le.stress_drop.to_numpy(), ax=axes[0][3], label=f"experiment {name}", marker="x", color="k")
plot.save_to(fig, figures_dir, "fig5_model_vs_experiment")

# %% [markdown]
# ## Claims
#
# Each row: the paper's claim, the stated value and our tolerance, the value measured in this run,
# and the verdict. Alignment: the experiment is shifted so that its second detected event starts
# with the model's second.

# %%
st = paper.late_stats(run)
claims = [
    *paper.recurrence_claim("5", preset, {pressure: st["recurrence"]}),
    paper.thickness_claim("5", preset, {pressure: st["thickness_drop"]}),
]
claims += paper.record_claims("5", preset)  # the full model at the record's 8 MPa and 5.81 µm/s
if exp_cat is not None:
    claims += paper.experiment_claims("5", run, exp_cat, str(experiment))
lr = paper.late(at_record.catalogue)
duration_s = float((lr.t_end - lr.t_onset).mean()) if len(lr) else float("nan")
claims.append(
    paper.Claim(
        "5",
        f"{preset}, {pressure:g} MPa, {v_record:g} µm/s",
        "slip duration (information: the record's catalogue gives none)",
        "–",
        f"mean slip duration {duration_s:.3g} s",
        paper.UNTESTED,
        False,
    )
)
reproduce.show_claims(
    claims,
    "Fig. 5",
    {
        "recurrence": st["recurrence"],
        "stress_drop": st["stress_drop"],
        "thickness_drop": st["thickness_drop"],
        "slip_duration_record_v": duration_s,
        "stress_drop_record_v": paper.late_stats(at_record)["stress_drop"],
    },
)
