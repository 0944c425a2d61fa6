"""stzlab.events.velocity_changes: a drop at a load-point velocity step is the friction's
transient, not a slip event (left out of the catalogue, named in one warning).

Truth: a spring-slider with aging-law rate-and-state friction (a = 0.010, b = 0.009,
Dc = 20 µm, k = 0.005 MPa/µm, 5 MPa), integrated here by scipy under load-point velocity
steps 10 -> 1 -> 10 -> 1 µm/s at 120, 220 and 280 s, sampled at 100 Hz with noise. At each
step-down friction falls by about a ln 10 and recovers (a drop at the step); after the step
up it peaks (direct effect) and falls by b ln 10 (a drop starting ~35 µm of load-point
travel after the step). One real stick-slip drop of 0.2 MPa is added at 245 s, 250 µm after
the step up: it stays. A threshold (TRANSIENT_SLIP = 50 µm) ten times smaller keeps the
step-up drop; ten times larger finds no step at all. A load point jolted by each slip event
of a constant-velocity record is no step either.
"""

import math

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp

from stzlab import events
from stzlab.events import velocity_changes
from stzlab.events.catalogue import catalogue_meta
from stzlab.testing import synthetic

STEPS = ((0.0, 10.0), (120.0, 1.0), (220.0, 10.0), (280.0, 1.0))
SPAN, RATE = 380.0, 100.0
REAL_ONSET, REAL_DROP = 245.0, 0.2


def _rsf_record(a=0.010, b=0.009, dc=20.0, sigma=5.0, k=0.005, mu0=0.6, noise=2e-4, seed=0):
    """time [s], shear_stress [MPa], normal_stress [MPa], lp_disp [µm] of the spring-slider."""
    v0 = STEPS[0][1]

    def rhs(_, y, v_lp):
        tau, ln_theta = y
        v = v0 * np.exp((tau / sigma - mu0 - b * (ln_theta + math.log(v0 / dc))) / a)
        return [k * (v_lp - v), np.exp(-ln_theta) - v / dc]

    t = np.arange(round(SPAN * RATE)) / RATE
    ends = [s[0] for s in STEPS[1:]] + [SPAN]
    y, tau, v_lp = [sigma * mu0, math.log(dc / v0)], [], np.empty(t.size)
    for (t0, v), t1 in zip(STEPS, ends):
        sel = (t >= t0) & (t < t1)
        s = solve_ivp(rhs, (t0, t1), y, "LSODA", t_eval=np.append(t[sel], t1), rtol=1e-10, atol=1e-12, args=(v,))
        tau.append(s.y[0, :-1])
        y, v_lp[sel] = s.y[:, -1], v
    tau = np.concatenate(tau)
    since = t - REAL_ONSET  # the real event: a 50 ms fall, then reloading at k v over 4 s
    tau -= (
        REAL_DROP
        * np.where(since < 0.05, 0.5 - 0.5 * np.cos(np.pi * np.clip(since, 0, 0.05) / 0.05), 1.0)
        * (np.clip(1 - (since - 0.05) / 4.0, 0, 1) * (since >= 0))
    )
    lp = np.concatenate(([0.0], np.cumsum(v_lp[:-1] / RATE)))
    tau += np.random.default_rng(seed).normal(0, noise, t.size)
    return pd.DataFrame({"time": t, "shear_stress": tau, "normal_stress": sigma, "lp_disp": lp})


@pytest.fixture(scope="module")
def record():
    return _rsf_record()


def test_the_steps_of_the_load_point_are_found(record):
    found = velocity_changes.step_transients(record["time"], record["lp_disp"])
    assert [s.t_step for s in found] == pytest.approx([120.0, 220.0, 280.0], abs=0.02)
    assert [s.v_after for s in found] == pytest.approx([1.0, 10.0, 1.0], rel=1e-3)


def test_drops_at_velocity_steps_are_not_events_and_a_real_one_stays(record):
    cat = events.detect(record)
    assert len(cat) == 1
    assert cat["t_onset"].iloc[0] == pytest.approx(REAL_ONSET, abs=0.05)
    assert cat["stress_drop"].iloc[0] == pytest.approx(REAL_DROP, rel=0.1)
    notes = [w for w in catalogue_meta(cat).warnings if "velocity steps" in w]
    assert len(notes) == 1 and notes[0].startswith("3 drop(s) at load-point velocity steps (t = 120.0, 223.")
    assert "280.0 s) are not slip events" in notes[0]


@pytest.mark.parametrize("factor, kept", [(0.1, 2), (10.0, 4)])
def test_the_transient_threshold(record, monkeypatch, factor, kept):
    # 5 µm: the step-up drop (onset ~35 µm after its step) is kept as an event besides the
    # real one; 500 µm: the 100 s at 1 µm/s (100 µm) are too short a loading to be a step's
    # side (velocity_changes._held), so every drop is an event
    monkeypatch.setattr(velocity_changes, "TRANSIENT_SLIP", velocity_changes.TRANSIENT_SLIP * factor)
    assert len(events.detect(record)) == kept


def test_a_constant_velocity_stick_slip_record_keeps_every_event():
    # the synthetic glass-bead record: the load point moves at one rate, no step is found and
    # the catalogue's events are those of the record without lp_disp
    rec = synthetic.generate(synthetic.SHAPES["glass_beads"])
    assert velocity_changes.step_transients(rec.table["time"], rec.table["lp_disp"]) == []
    cat = events.detect(rec.table)
    bare = events.detect(rec.table.drop(columns="lp_disp"))
    assert len(cat) >= 20
    for name in ("t_onset", "t_end", "stress_drop", "duration"):
        np.testing.assert_array_equal(cat[name], bare[name])
    assert not [w for w in catalogue_meta(cat).warnings if "velocity steps" in w]


def test_p655_s_drops_at_its_velocity_steps_down_are_named():
    # real data: the reduced p655 record slides stably through velocity steps; its two drops
    # are the direct effect of steps down (docs/events.md, p655: ~220 -> 20 µm/s at 3093.3 s,
    # ~230 -> 0.3 µm/s at 3879.0 s), so the catalogue is empty and one line names them
    from tests.events.test_events import _p655_reduced

    _, table = _p655_reduced()
    cat = events.detect(table)
    assert len(cat) == 0
    notes = [w for w in catalogue_meta(cat).warnings if "velocity steps" in w]
    assert notes and notes[0].startswith("2 drop(s) at load-point velocity steps (t = 3093.3, 3879.0 s)")


def test_a_load_point_jolted_at_each_event_is_no_step():
    # the glass-bead record whose load point jumps 5 µm during each drop (a compliant
    # transducer mount): brief fast pieces of lp_disp are not steps, every event stays
    rec = synthetic.generate(synthetic.SHAPES["glass_beads"])
    t = rec.table["time"].to_numpy()
    jolt = sum(5.0 * np.clip((t - a) / (b - a), 0, 1) for a, b in zip(rec.truth.t_onset, rec.truth.t_end))
    jolted = rec.table.assign(lp_disp=rec.table["lp_disp"] + jolt)
    found = velocity_changes.step_transients(t, jolted["lp_disp"])
    assert found == []
    cat, bare = events.detect(jolted), events.detect(rec.table.drop(columns="lp_disp"))
    np.testing.assert_array_equal(cat["t_onset"], bare["t_onset"])


def _slide_pause_slide(v_pause, pause, rate=100.0, slide=20.0, noise=1e-5, seed=0):
    """(time [s], lp_disp [µm]): 10 µm/s for ``slide`` s, ``v_pause`` [µm/s] for ``pause`` s,
    10 µm/s again, sampled at ``rate`` Hz with ``noise`` µm of transducer noise."""
    t = np.arange(round((2 * slide + pause) * rate)) / rate
    v = np.where((t >= slide) & (t < slide + pause), v_pause, 10.0)
    lp = np.concatenate(([0.0], np.cumsum(v[:-1] / rate)))
    return t, lp + np.random.default_rng(seed).normal(0.0, noise, t.size)


@pytest.mark.parametrize(
    "v_pause, pause, sides",
    [
        (5e-4, 20.0, 2),  # below HOLD_VELOCITY (1e-3 µm/s): a hold, 20 s of it a side of both steps
        (5e-3, 20.0, 0),  # above it: slow sliding, 0.1 µm of travel is no loading of its own
        (0.0, 3.0, 2),  # a hold of 3 s: over HOLD_SECONDS (1 s), a side
        (0.0, 0.3, 0),  # a pause of 0.3 s: a jolt of the load point, no step
    ],
)
def test_a_hold_is_a_steps_side_below_a_thousandth_of_a_micron_per_second_for_a_second(v_pause, pause, sides):
    """docs/events.md: a step's side is 50 µm of travel or a hold for 1 s, a hold being a
    load point slower than 1e-3 µm/s. Each case sits within a factor 2-5 of one of the two
    rules, so either moved tenfold turns it around: the steps into and out of the pause are
    found, with the transient into a hold lasting the hold, or neither is."""
    t, lp = _slide_pause_slide(v_pause, pause)
    found = velocity_changes.step_transients(t, lp)
    assert len(found) == sides, found
    if sides:
        assert [s.t_step for s in found] == pytest.approx([20.0, 20.0 + pause], abs=0.02)
        assert found[0].t_end == pytest.approx(20.0 + pause, abs=0.02)
