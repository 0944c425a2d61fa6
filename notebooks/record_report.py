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
# # One lab record: events, velocity steps and an STZ fit
#
# Written by `stzlab report RECORD --out DIR` (stzlab.paper.record): where the record comes
# from and how it is sampled, its slip events (stzlab.events.detect with its defaults), RSF
# fits of the velocity steps found in it, and the STZ model fitted to its event statistics,
# run under the record's loading and aligned on the first late event.

# %%
import pandas as pd
from IPython.display import Markdown, display

import stzlab
from stzlab import plot
from stzlab.paper import record as report

# %% tags=["parameters"]
record = None  # path of the lab record (set by `stzlab report`)
normal_stress = None  # constant normal stress [MPa] replacing the file's column; None: the file's
columns = None  # column map (--columns), None: the readers' aliases
file_format = None  # reader (--format); None: detected from the content
fit = True  # False: skip the STZ fit (--no-fit)
params = None  # start of the STZ fit (preset or file); None: stzlab.paper.record.FIT_START
vary = None  # comma-separated STZ parameters fitted; None: fit stz's default set (fitting.stz_defaults)
detector = None  # detector settings {field: value} (the events options); None: the detector's defaults
objective = None  # STZ fit objective; None: fit stz's default (waveform)
max_steps = 6  # most velocity steps fitted
figures_dir = None  # directory for PNG copies of the figures; None: inline only

# %% [markdown]
# ## Provenance and sampling

# %%
report.plain_warnings()
table = report.read_stick_slip(record, normal_stress=normal_stress, columns=columns, format=file_format)
prov = report.provenance(table, record)
print(f"stzlab {stzlab.__version__}")
print(f"file     {prov['file']}\nsha256   {prov['sha256']}\nformat   {prov['format']}")
print(f"rows     {prov['rows']}, t = {prov['time_span_s'][0]:g} … {prov['time_span_s'][1]:g} s")
print(f"sampling {', '.join(f'{r:g} Hz' for r in prov['sampling_rates_hz']) or 'irregular'}")
for line in prov["warnings"]:  # the reader's notes; doubts about the values follow with the events
    print(f"note: {line}")
display(pd.DataFrame(prov["columns"]))

# %% [markdown]
# ## Slip events

# %%
cat, summary, late = report.event_catalogue(table, detector)
for line in report.record_warnings(table, cat):
    print(f"warning: {line}")
fig = plot.events_figure(table, cat, title=f"{prov['file']}: {len(cat)} slip event(s)")
plot.save_to(fig, figures_dir, "record_events")
display(pd.Series(summary, name="all events"))
display(pd.Series(late, name="late events (after the first)"))

# %%
if len(cat):
    fig = plot.catalogue_figure(cat, title="per-event values over the record")
    plot.save_to(fig, figures_dir, "record_catalogue")
    display(cat.head(50))

# %% [markdown]
# ## Velocity steps (rate-and-state, aging law, stiffness fitted)
# Found and fitted as `stzlab fit rsf FILE` does (docs/rsf.md §5–6): the same windows, detrend
# rule and routes, so both give the same a − b. The table lists the windows each fit used.

# %%
steps = report.velocity_steps(table, max_steps=max_steps)
fitted = [s for s in steps if s.result is not None]
if not steps:
    display(
        Markdown(
            "No velocity step found in the record (constant load-point velocity, or no "
            "`lp_disp`/`mu` column): no RSF fit."
        )
    )
else:
    display(pd.DataFrame(report.step_rows(steps)))
if fitted:
    from stzlab.cli._plots import step_panels  # the panels of `fit rsf --plot`

    fig = plot.rsf_steps_figure(step_panels(fitted))
    plot.save_to(fig, figures_dir, "record_rsf_steps")

# %% [markdown]
# ## STZ fit to the stacked cycles and the event statistics

# %%
result = overlay = None
if not fit:
    display(Markdown("STZ fit skipped (`--no-fit`)."))
elif report.fit_skip_reason(cat):
    display(Markdown(f"STZ fit skipped: {report.fit_skip_reason(cat)}."))
else:
    result = report.fit_stz_record(
        table, params=params, vary=vary.split(",") if vary else None, detector=detector, objective=objective
    )
    doubts = result.doubts(uncertainties=False)
    if doubts:
        display(Markdown("**Doubts about this fit:**\n" + "\n".join(f"- {d}" for d in doubts)))
    print(result.report())
    overlay = report.overlay_of(table, result)
    fitted_text = ", ".join(
        f"{k} = {result.values[k]:.4g} ± {result.stderr[k] or float('nan'):.2g}" for k in result.json_names
    )
    fig = plot.stz_fit_figure(
        overlay.record,
        overlay.model,
        overlay.record_events,
        overlay.model_events,
        overlay.bands,
        overlay.shift,
        title=f"STZ fit: {fitted_text}",
    )
    plot.save_to(fig, figures_dir, "record_stz_fit")
    display(pd.DataFrame(overlay.statistics))
    from stzlab.plot.stz_checks import stz_checks_figure

    cycles = report.cycles_of(table, result, detector)
    fig = stz_checks_figure(
        cycles.record,
        cycles.stderr,
        cycles.model,
        result.details.out_of_sample,
        cycles.fitted,
        title="STZ fit: stacked cycles and the best set out of sample",
    )
    plot.save_to(fig, figures_dir, "record_stz_checks")
    display(pd.DataFrame(result.details.out_of_sample))

# %%
if overlay is not None and len(overlay.record_events) >= 2:
    ev = overlay.record_events
    t0 = float(ev.t_onset.iloc[0]) - 0.3 * float(ev.recurrence.iloc[1])
    t1 = float(ev.t_onset.iloc[min(3, len(ev) - 1)]) + 0.3 * float(ev.recurrence.iloc[1])
    fig, axes = plot.subplots(1, 1, width=10, height=3.6)
    plot.model_overlay(overlay.record, overlay.model, ax=axes[0, 0], shift=overlay.shift, model_label="STZ fit")
    axes[0, 0].set_xlim(t0, t1)
    plot.plain_title(axes[0, 0], "a few cycles, record and model aligned")
    plot.save_to(fig, figures_dir, "record_stz_cycles")

# %% [markdown]
# ## Summary (the JSON written beside this report)

# %%
doc = report.report_json(prov, summary, late, steps, fit=result, fit_start=params, overlay=overlay)
report.publish(doc)
print(
    f"{summary['n_events']} slip event(s); {len(fitted)} of {len(steps)} velocity step(s) fitted; "
    f"STZ fit {'done' if result is not None else 'not run'}"
)
