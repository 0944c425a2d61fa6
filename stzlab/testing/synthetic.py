"""Realistic stick-slip records with known truth, for testing event detection and readers.

A record is built in friction units and scaled by the normal stress, as a biaxial
experiment under displacement control behaves: the shear stress loads at a rate set by
the apparatus (k v, MPa/s), so friction loads at k v / sigma_n, and a slip event drops
friction by about the same amount at every normal stress (stress drop and recurrence grow
with sigma_n, the paper's Fig. 8). Each stick rolls over before failure (the loading rate
falls by ``rollover`` at the peak); each drop is a half-cosine ("sinusoid shoulders") of
duration ``drop_duration``. Optional: small events inside sticks, irregular recurrence
(coefficient of variation ``cv``), linear and slow-wave drift, a velocity step and a
normal-stress step, generation at ``source_hz`` and decimation to ``rate_hz`` through
a zero-phase Bessel anti-alias filter (a ms drop becomes a rounded, 0.5-1 s one at
10 Hz), white noise, irregular time steps.

Truth is measured on the noise-free record at the recorded times, independently of any
detector: for each generated event, the onset is the sample of the stress maximum and the
end the sample of the minimum around it; stress drop = max - min [MPa]. An event whose
recorded drop is below a quarter of its nominal size (smeared into a neighbour by the
anti-alias filter) is not in the truth. A step in normal stress is listed in
``Record.steps``; it is not an event.

    rec = synthetic.generate(synthetic.SHAPES["glass_beads"])
    rec.table        # canonical columns: time [s], shear_stress [MPa], normal_stress, ...
    rec.truth        # t_onset, t_end, duration [s], stress_drop [MPa], thickness_drop [µm], kind
    rec.to_csv(path) # pandas-style CSV: unnamed index column, Penn State names (LPDisp, ...)

Shapes and what they were chosen to resemble: docs/events.md §Synthetic records.
"""

import dataclasses

import numpy as np
import pandas as pd

from ..errors import ParameterError
from ..recordmeta import RecordMeta, with_record_meta
from .psu_frame import to_psu_frame
from .scoring import score  # noqa: F401  (synthetic.score)
from .shapes import SHAPES, Shape, decimated  # noqa: F401  (synthetic.SHAPES, ...)


@dataclasses.dataclass(frozen=True)
class Record:
    """A generated record: ``table`` (canonical columns), ``truth`` (one row per event),
    ``steps`` (normal-stress steps: time [s], duration [s], from, to [MPa]) and ``shape``."""

    table: pd.DataFrame
    truth: pd.DataFrame
    steps: list
    shape: Shape

    def to_csv(self, path, extra=True):
        """Write as pandas writes a lab's DataFrame: ``df.to_csv(path)`` with the unnamed
        index column and Penn State names; ``extra`` adds acoustic-emission-like columns
        and time to the next failure start and end."""
        to_psu_frame(self, extra=extra).to_csv(path)
        return path


def _cycles(shape, rng):
    """Event sequence in friction units: list of dicts with the stick start ``e0``, onset
    ``t``, duration ``d``, trough friction ``m0``, rise ``R``, loading rate at the peak
    ``r_end`` [1/s] and an optional small event (time, size, duration); and the (possibly
    moved) normal-stress step."""
    sn1 = shape.normal_stress
    d_lo, d_hi = shape.drop_duration
    dmu = shape.drop / sn1
    rate = shape.drop / max(shape.recurrence - 0.5 * (d_lo + d_hi), 1e-9)  # MPa/s
    norm = 1.0 - shape.rollover / 4.0
    step = list(shape.normal_step) if shape.normal_step else None
    cycles, e0, k = [], 0.0, 0
    margin = 2.0 * d_hi + 0.5
    while True:
        sn = _sn_at(e0, step, sn1)
        vf = _vfactor(e0, shape.velocity_step)
        rise = dmu * max(1.0 + shape.cv * float(np.clip(rng.standard_normal(), -2.5, 2.5)), 0.2)
        T = rise * sn / (rate * vf)
        d = float(rng.uniform(d_lo, d_hi))
        if e0 + T + d + margin > shape.duration:
            break
        if step and e0 <= step[0] < e0 + T and len(step) < 4:
            step = [e0 + 0.5 * T, step[1], step[2], True]  # snapped to the stick's middle
        small = None
        k += 1
        if shape.small_every and k % shape.small_every == 0:
            small = (e0 + T * rng.uniform(0.5, 0.7), shape.small_fraction * rise, 0.5 * d)
        r_end = rise * (1 - shape.rollover) / norm / T
        cycles.append(
            {"e0": e0, "t": e0 + T, "d": d, "m0": shape.trough / sn1, "R": rise, "T": T, "r_end": r_end, "small": small}
        )
        e0 += T + d
    return cycles, (tuple(step[:3]) if step else None)


def _sn_at(t, step, sn1):
    if not step:
        return sn1
    return sn1 + (step[1] - sn1) * _smoothstep((t - step[0]) / step[2])


def _vfactor(t, vstep):
    return 1.0 if not vstep or t < vstep[0] else float(vstep[1])


def _smoothstep(x):
    """Half-cosine step from 0 (x <= 0) to 1 (x >= 1)."""
    x = np.clip(x, 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * x))


def _friction(t, cycles, shape):
    """Noise-free friction [-] at times t (array) from the cycle list."""
    a, norm = shape.rollover, 1.0 - shape.rollover / 4.0
    mu = np.full(t.shape, cycles[0]["m0"] if cycles else shape.trough / shape.normal_stress)
    starts = np.array([c["e0"] for c in cycles] + [np.inf])
    k = np.searchsorted(starts, t, side="right") - 1
    tail = k >= len(cycles)
    for j, c in enumerate(cycles + [None]):
        sel = (k == j) | (tail & (j == len(cycles)))
        if not sel.any():
            continue
        tt = t[sel]
        if c is None:  # after the last event: keep loading as the last stick began
            last = (
                cycles[-1]
                if cycles
                else {"e0": 0.0, "t": shape.recurrence, "d": 0.0, "m0": mu[0], "R": shape.drop / shape.normal_stress}
            )
            e0 = last["t"] + last["d"] if cycles else 0.0
            T = last["t"] - last["e0"] if cycles else shape.recurrence
            s = (tt - e0) / T
            mu[sel] = last["m0"] + last["R"] * np.where(s < 1, (s - a * s**4 / 4) / norm, s)
            continue
        s = np.clip((tt - c["e0"]) / c["T"], 0.0, 1.0)
        stick = c["m0"] + c["R"] * (s - a * s**4 / 4) / norm
        small = 0.0 if c["small"] is None else c["small"][1]
        if c["small"] is not None:
            ts, size, ds = c["small"]
            stick = stick - size * _smoothstep((tt - ts) / ds)
        dt = tt - c["t"]
        D = c["R"] + c["r_end"] * c["d"] - small
        drop = c["m0"] + c["R"] - small + c["r_end"] * dt - D * _smoothstep(dt / c["d"])
        mu[sel] = np.where(dt <= 0, stick, drop)
    return mu


def _signals(t, cycles, step, shape):
    """Noise-free (shear stress [MPa], normal stress [MPa], thickness [µm], lp_disp [µm])."""
    mu = _friction(t, cycles, shape)
    sn1 = shape.normal_stress
    sn = np.full(t.shape, sn1) if not step else sn1 + (step[1] - sn1) * _smoothstep((t - step[0]) / step[2])
    amp, period = shape.wave
    tau = sn * mu + shape.drift * t + amp * np.sin(2 * np.pi * t / period)
    # thickness: dilates with friction on the stick, compacts in slips and under normal load
    h = 2000.0 + 30.0 * (mu - shape.trough / sn1) / max(shape.drop / sn1, 1e-12) - 20.0 * (sn - sn1) / sn1 - 0.05 * t
    v = (
        np.where(
            t < (shape.velocity_step[0] if shape.velocity_step else np.inf),
            1.0,
            shape.velocity_step[1] if shape.velocity_step else 1.0,
        )
        * shape.velocity
    )
    lp = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))))
    return tau, sn, h, lp


def _decimate(values, q):
    """Anti-alias filter and decimate by integer q, in stages of at most 10: each stage is a
    zero-phase (forward-backward) 4th-order Bessel low-pass at half the new Nyquist
    frequency, which smears a sharp drop over about two new samples per side and rounds
    the peak without ringing, then keeps every f-th sample."""
    from scipy import signal

    out = values
    while q > 1:
        f = next(f for f in range(min(q, 10), 1, -1) if q % f == 0)
        sos = signal.bessel(4, 0.5 / f, output="sos", norm="phase")
        out = signal.sosfiltfilt(sos, out)[::f]
        q //= f
    return out


def _record_times(shape, rng):
    """Recorded times: uniform at rate_hz with ``irregular`` dropped or shifted samples."""
    dt = 1.0 / shape.rate_hz
    t = np.arange(int(round(shape.duration * shape.rate_hz)) + 1) * dt
    n = t.size
    pos = rng.choice(np.arange(5, n - 5), size=min(shape.irregular, max(n - 10, 0)), replace=False)
    for i, p in enumerate(sorted(pos)):
        t[p] += (0.3 if i % 2 else -0.3) * dt  # shifted sample
    drop = sorted(pos)[::3]
    return np.delete(t, drop)


def _validate(shape):
    checks = [
        ("duration", shape.duration > 0),
        ("rate_hz", shape.rate_hz > 0),
        ("normal_stress", shape.normal_stress > 0),
        ("drop", shape.drop > 0),
        ("recurrence", shape.recurrence > max(shape.drop_duration)),
        ("cv", 0 <= shape.cv < 1),
        ("noise", shape.noise >= 0),
        ("rollover", 0 <= shape.rollover < 1),
        ("drop_duration", 0 < shape.drop_duration[0] <= shape.drop_duration[1]),
    ]
    bad = [name for name, ok in checks if not ok]
    if bad:
        raise ParameterError(f"synthetic shape {shape.name!r}: invalid {', '.join(bad)}")
    if shape.source_hz and (shape.source_hz / shape.rate_hz) % 1:
        raise ParameterError(f"synthetic shape {shape.name!r}: source_hz must be an integer multiple of rate_hz")


def generate(shape, seed=None):
    """A :class:`Record` of ``shape`` (a :class:`Shape` or a name in :data:`SHAPES`).

    ``seed`` overrides ``shape.seed``. The event sequence depends on the seed only, not on
    the sampling, so ``dataclasses.replace(shape, rate_hz=10)`` is the same experiment
    recorded (decimated) at 10 Hz.
    """
    if isinstance(shape, str):
        if shape not in SHAPES:
            raise ParameterError(f"unknown synthetic shape {shape!r}; known: {sorted(SHAPES)}")
        shape = SHAPES[shape]
    if seed is not None:
        shape = dataclasses.replace(shape, seed=int(seed))
    _validate(shape)
    rng = np.random.default_rng(shape.seed)
    cycles, step = _cycles(shape, rng)
    times = _record_times(shape, rng)
    source = shape.source_hz or shape.rate_hz
    q = int(round(source / shape.rate_hz))
    if q > 1:  # generate finely (with a lead-in and tail against filter edge effects)
        pad = 2.0 / shape.rate_hz * 40
        fine = np.arange(-pad, shape.duration + pad, 1.0 / source)
        fine = fine[: (fine.size // q) * q]
        clean = [np.interp(times, fine[::q], _decimate(s, q)) for s in _signals(fine, cycles, step, shape)]
    else:
        clean = list(_signals(times, cycles, step, shape))
    tau, sn, h, lp = clean
    truth = _truth(times, tau, h, cycles, shape)
    level = shape.noise * float(np.mean(tau))
    noisy_tau = tau + rng.normal(0.0, level, tau.size) if level else tau.copy()
    table = pd.DataFrame(
        {
            "time": times,
            "lp_disp": lp,
            "shear_stress": noisy_tau,
            "normal_stress": sn + rng.normal(0.0, shape.noise * shape.normal_stress, sn.size),
            "layer_thickness": h + rng.normal(0.0, 0.05, h.size),
        }
    )
    with_record_meta(table, RecordMeta(source=f"synthetic:{shape.name}"))
    steps = [] if not step else [{"time": step[0], "duration": step[2], "from": shape.normal_stress, "to": step[1]}]
    return Record(table=table, truth=truth, steps=steps, shape=shape)


def _truth(t, tau, h, cycles, shape):
    """Truth catalogue from the noise-free recorded stress (see module docstring)."""
    dt = 1.0 / shape.rate_hz
    pad = 4 * dt + (2.0 * dt * 10 if shape.source_hz and shape.source_hz > shape.rate_hz else 0.0)
    spans = []
    sn1 = shape.normal_stress
    for c in cycles:
        if c["small"] is not None:
            ts, size, ds = c["small"]
            spans.append((ts, ds, "small", size * sn1))
        spans.append((c["t"], c["d"], "large", c["R"] * sn1))
    rows = []
    for j, (t0, d, kind, nominal) in enumerate(spans):
        lo = max(t0 - pad, spans[j - 1][0] + spans[j - 1][1] if j else -np.inf)
        hi = min(t0 + d + pad, spans[j + 1][0] if j + 1 < len(spans) else np.inf)
        mid = t0 + 0.5 * d
        a = np.flatnonzero((t >= lo) & (t <= mid))
        b = np.flatnonzero((t >= mid) & (t <= hi))
        if a.size == 0 or b.size == 0:
            continue
        p, q = a[np.argmax(tau[a])], b[np.argmin(tau[b])]
        if tau[p] - tau[q] < VISIBLE * nominal:  # smeared into its neighbour: not in the record
            continue
        rows.append(
            {
                "t_onset": t[p],
                "t_end": t[q],
                "duration": t[q] - t[p],
                "stress_drop": tau[p] - tau[q],
                "thickness_drop": h[p] - h[q],
                "kind": kind,
                "shear_stress_peak": tau[p],
            }
        )
    truth = pd.DataFrame(
        rows, columns=["t_onset", "t_end", "duration", "stress_drop", "thickness_drop", "kind", "shear_stress_peak"]
    )
    units = {
        "t_onset": "s",
        "t_end": "s",
        "duration": "s",
        "stress_drop": "MPa",
        "thickness_drop": "µm",
        "kind": "",
        "shear_stress_peak": "MPa",
    }
    return with_record_meta(truth, RecordMeta(units=units))


#: a generated event is in the truth only if the recorded (noise-free) drop is at least this
#: fraction of its nominal size (a small event close to a large one can vanish in decimation)
VISIBLE = 0.25
