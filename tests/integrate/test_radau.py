"""Tests of the compiled Radau IIA integrator (stzlab.integrate.radau) and its kernel dispatch,
on the test build (tests/integrate/radau_testbuild.py: the same sources, a dispatch over the test problems).

Truth comes from closed forms (problem 92, y' = y), from scipy's Radau at tight tolerance
(van der Pol, Robertson), from the published Radau IIA tableau and from finite differences.
"""

import inspect
import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from stzlab import jitcache as _jitcache
from stzlab.integrate.radau import constants as R
from stzlab.integrate.radau import linalg

from . import radau_testbuild

# the integrator compiled with a dispatch over the test problems (ids 90-93): tests/integrate/radau_testbuild.py
_build = radau_testbuild.load()
core, _kernels, tp = _build.core, _build.dispatch, _build.testproblems

VDP_TH = np.array([1e3])
VDP_Y0 = np.array([2.0, 0.0])
VDP_T_END = 1700.0  # past the first two zero crossings of y[0]
VDP_T_OUT = np.array([100.0, 500.0, 900.0, 1000.0, 1700.0])
VDP_SCALE = np.array([1.0, 1e-3])  # typical magnitudes on the slow branch
ROB_TH = np.array([0.04, 3e7, 1e4, 0.5])
ROB_Y0 = np.array([1.0, 0.0, 0.0])
ROB_T_END = 1e5
ROB_T_OUT = np.array([1e-3, 1.0, 100.0, 1e4, 1e5])
ROB_SCALE = np.array([1.0, 1e-5, 1.0])
LIN_TH = np.array([0.1, 1.0, 1e4])  # a, omega, lam (stiffness ratio 1e4 / 0.1)
LIN_Y0 = np.array([1.0, 0.5, 0.0])
LIN_T_END = 10.0
LIN_T_OUT = np.array([1.0, 3.0, 7.0, 10.0])
FAULTY = 93  # y' = y (+ jump for t >= t_jump), y(0) = 1


def faulty_th(t_nan=np.inf, y_guard=np.inf, level=0.0, t_jump=np.inf, jump=0.0):
    return [t_nan, y_guard, level, t_jump, jump]


def run(
    model,
    th,
    y0,
    t_end,
    rtol,
    scale,
    t_out=(),
    record=False,
    first_step=0.0,
    max_step=np.inf,
    max_steps=10**6,
    max_events=-1,
):
    """radau5 with atol = rtol * scale; returns the result tuple as a dict."""
    opts = core.options(
        rtol,
        float(rtol) * np.asarray(scale, float),
        record_steps=record,
        first_step=first_step,
        max_step=max_step,
        max_steps=max_steps,
        max_events=max_events,
    )
    res = core.radau5(
        model, np.asarray(th, float), 0.0, np.asarray(y0, float), float(t_end), np.asarray(t_out, float), opts
    )
    keys = ("status", "t", "y", "y_out", "n_out", "t_steps", "y_steps", "ev_t", "ev_y", "ev_dir", "stats")
    return dict(zip(keys, res))


@pytest.fixture(scope="module")
def vdp_ref():
    f, j = tp.python_functions(tp.vdp_rhs, tp.vdp_jac, VDP_TH, 2)
    sol = solve_ivp(
        f,
        (0.0, VDP_T_END),
        VDP_Y0,
        method="Radau",
        jac=j,
        rtol=1e-11,
        atol=1e-13,
        t_eval=VDP_T_OUT,
        events=lambda t, y: y[0],
    )
    assert sol.success
    return sol


@pytest.fixture(scope="module")
def rob_ref():
    f, j = tp.python_functions(tp.robertson_rhs, tp.robertson_jac, ROB_TH, 3)
    sol = solve_ivp(f, (0.0, ROB_T_END), ROB_Y0, method="Radau", jac=j, rtol=1e-12, atol=1e-20, t_eval=ROB_T_OUT)
    assert sol.success
    return sol


def scaled_err(y, ref, scale):
    return float(np.max(np.abs(y - ref) / (np.abs(ref) + scale)))


# ------------------------------------------------------------------ method coefficients
def test_transformation_block_diagonalises_radau_iia_matrix():
    s6 = math.sqrt(6.0)
    a = np.array(
        [
            [(88 - 7 * s6) / 360, (296 - 169 * s6) / 1800, (-2 + 3 * s6) / 225],
            [(296 + 169 * s6) / 1800, (88 + 7 * s6) / 360, (-2 - 3 * s6) / 225],
            [(16 - s6) / 36, (16 + s6) / 36, 1 / 9],
        ]
    )
    t = np.array([[R.T11, R.T12, R.T13], [R.T21, R.T22, R.T23], [R.T31, 1.0, 0.0]])
    ti = np.array([[R.TI11, R.TI12, R.TI13], [R.TI21, R.TI22, R.TI23], [R.TI31, R.TI32, R.TI33]])
    np.testing.assert_allclose(t @ ti, np.eye(3), atol=1e-14)
    lam = np.array([[R.GAMMA, 0, 0], [0, R.ALPHA, -R.BETA], [0, R.BETA, R.ALPHA]])
    np.testing.assert_allclose(ti @ np.linalg.inv(a) @ t, lam, atol=1e-12)
    # collocation nodes are the row sums of A
    np.testing.assert_allclose(a.sum(axis=1), [R.C1, R.C2, 1.0], atol=1e-15)


def test_embedded_estimate_annihilates_cubics():
    # err = gamma0 h f0 + sum e_i z_i must vanish for y = t^k, k <= 3 (estimate is O(h^4))
    c = np.array([R.C1, R.C2, 1.0])
    e = np.array([R.DD1, R.DD2, R.DD3]) / R.GAMMA
    g0 = 1.0 / R.GAMMA
    assert abs(g0 + e @ c) < 1e-14  # k = 1: f0 = 1
    for k in (2, 3):
        assert abs(e @ c**k) < 1e-14  # f0 = 0
    assert abs(e @ c**4) > 1e-3  # and not beyond


@pytest.mark.parametrize("dtype", [np.float64, np.complex128])
def test_lu_solve_matches_numpy(dtype):
    rng = np.random.default_rng(1)
    for n in (1, 2, 3, 4):
        a = rng.normal(size=(n, n)).astype(dtype)
        if dtype is np.complex128:
            a += 1j * rng.normal(size=(n, n))
        if n > 1:
            a[0, 0] = 0.0  # forces a row swap
        b = rng.normal(size=n).astype(dtype)
        lu = a.copy()
        piv = np.empty(n, np.int64)
        assert linalg.lu_factor(lu, piv) == 0
        x = b.copy()
        linalg.lu_solve(lu, piv, x)
        np.testing.assert_allclose(x, np.linalg.solve(a, b), rtol=1e-10, atol=1e-12)


def test_lu_reports_singular_matrix():
    a = np.array([[1.0, 2.0], [2.0, 4.0]])
    assert linalg.lu_factor(a, np.empty(2, np.int64)) == 2


# ------------------------------------------------------------------ Jacobians
@pytest.mark.parametrize(
    "model, th, y",
    [
        (90, VDP_TH, np.array([1.3, -0.7])),
        (91, ROB_TH, np.array([0.8, 3e-5, 0.2])),
        (92, LIN_TH, np.array([0.3, -0.4, 0.9])),
        (93, np.array(faulty_th(5.0, 10.0, 2.0, 0.1, 3.0)), np.array([1.7])),
    ],
)
def test_jacobian_matches_central_differences(model, th, y):
    n = y.size
    jm = np.empty((n, n))
    _kernels.jac(model, 0.5, y, th, jm)
    fd = np.empty((n, n))
    fp = np.empty(n)
    fm = np.empty(n)
    for k in range(n):
        d = 1e-6 * max(abs(y[k]), 1e-4)
        yp, ym = y.copy(), y.copy()
        yp[k] += d
        ym[k] -= d
        _kernels.rhs(model, 0.5, yp, th, fp)
        _kernels.rhs(model, 0.5, ym, th, fm)
        fd[:, k] = (fp - fm) / (2 * d)
    np.testing.assert_allclose(jm, fd, rtol=1e-6, atol=1e-8 * np.abs(fd).max())


# ------------------------------------------------------------------ linear problem, closed form
def test_linear_problem_error_proportional_to_tolerance():
    exact = tp.linear_exact(LIN_T_OUT, LIN_Y0, LIN_TH)
    errs = []
    for rtol in (1e-5, 1e-7, 1e-9):
        r = run(92, LIN_TH, LIN_Y0, LIN_T_END, rtol, np.ones(3), LIN_T_OUT)
        assert r["status"] == R.SUCCESS and r["n_out"] == LIN_T_OUT.size
        assert r["t"] == LIN_T_END
        np.testing.assert_array_equal(r["y"], r["y_out"][-1])
        err = np.abs(r["y_out"] - exact).max()
        assert err < 2 * rtol, (rtol, err)
        errs.append(err)
    assert errs[0] > 10 * errs[1] > 100 * errs[2]


def test_linear_problem_event_times_match_closed_form():
    t_ev, d_ev = tp.linear_event_times(LIN_T_END, LIN_Y0, LIN_TH)
    assert t_ev.size == 3  # both directions occur
    r = run(92, LIN_TH, LIN_Y0, LIN_T_END, 1e-10, np.ones(3))
    assert r["status"] == R.SUCCESS
    np.testing.assert_allclose(r["ev_t"], t_ev, rtol=0, atol=1e-10)
    np.testing.assert_array_equal(r["ev_dir"], d_ev)
    np.testing.assert_allclose(r["ev_y"][:, 0], 0.0, atol=1e-10)  # g = y[0] = 0 there
    np.testing.assert_allclose(r["ev_y"], tp.linear_exact(t_ev, LIN_Y0, LIN_TH), atol=1e-9)


def test_many_events_and_limit():
    t_ev, d_ev = tp.linear_event_times(40.0, LIN_Y0, LIN_TH)
    assert t_ev.size > 8  # beyond the initial event buffer
    r = run(92, LIN_TH, LIN_Y0, 40.0, 1e-10, np.ones(3))
    np.testing.assert_allclose(r["ev_t"], t_ev, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(r["ev_dir"], d_ev)
    r = run(92, LIN_TH, LIN_Y0, 40.0, 1e-10, np.ones(3), max_events=5, record=True)
    assert r["status"] == R.EVENT_LIMIT and r["ev_t"].size == 5
    assert r["t"] == r["ev_t"][-1] == r["t_steps"][-1]
    assert abs(r["t"] - t_ev[4]) < 1e-9


# ------------------------------------------------------------------ stiff problems vs scipy
def test_van_der_pol_matches_scipy(vdp_ref):
    r = run(90, VDP_TH, VDP_Y0, VDP_T_END, 1e-8, VDP_SCALE, VDP_T_OUT)
    assert r["status"] == R.SUCCESS
    ref = vdp_ref.y.T
    assert scaled_err(r["y_out"], ref, VDP_SCALE) < 1e-6
    assert scaled_err(r["y"], ref[-1], VDP_SCALE) < 1e-6


def test_robertson_matches_scipy(rob_ref):
    r = run(91, ROB_TH, ROB_Y0, ROB_T_END, 1e-8, ROB_SCALE * 1e-2, ROB_T_OUT)
    assert r["status"] == R.SUCCESS
    ref = rob_ref.y.T
    assert scaled_err(r["y_out"], ref, 1e-3 * ROB_SCALE) < 1e-6
    np.testing.assert_allclose(r["y_out"].sum(axis=1), 1.0, atol=1e-9)  # mass conservation


@pytest.mark.parametrize("case", ["vdp", "rob"])
def test_error_decreases_with_tolerance(case, vdp_ref, rob_ref):
    if case == "vdp":
        model, th, y0, t_end, t_out, scale, ref = (90, VDP_TH, VDP_Y0, VDP_T_END, VDP_T_OUT, VDP_SCALE, vdp_ref.y.T)
    else:
        model, th, y0, t_end, t_out, scale, ref = (91, ROB_TH, ROB_Y0, ROB_T_END, ROB_T_OUT, ROB_SCALE, rob_ref.y.T)
    rtols = np.array([1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10])
    errs, steps = [], []
    for rtol in rtols:
        r = run(model, th, y0, t_end, rtol, scale, t_out)
        assert r["status"] == R.SUCCESS
        errs.append(scaled_err(r["y_out"], ref, scale))
        steps.append(r["stats"][1])
    errs = np.array(errs)
    slope = np.polyfit(np.log10(rtols), np.log10(errs), 1)[0]
    assert 0.8 < slope < 1.3, (slope, errs)
    assert np.all(errs < 10 * rtols + 2e-11), errs  # 2e-11: what the references resolve
    assert errs[-1] < 1e-3 * errs[0]
    assert np.all(np.diff(steps) > 0)  # tighter tolerance, more steps


def test_van_der_pol_events_match_scipy(vdp_ref):
    ref_t = vdp_ref.t_events[0]
    assert ref_t.size == 2
    r = run(90, VDP_TH, VDP_Y0, VDP_T_END, 1e-10, VDP_SCALE)
    np.testing.assert_allclose(r["ev_t"], ref_t, rtol=1e-8)
    np.testing.assert_array_equal(r["ev_dir"], [-1, 1])
    np.testing.assert_allclose(r["ev_y"][:, 0], 0.0, atol=1e-9)


# ------------------------------------------------------------------ dense output and steps
def test_dense_output_reproduces_step_states():
    base = run(90, VDP_TH, VDP_Y0, VDP_T_END, 1e-6, VDP_SCALE, record=True)
    ts, ys = base["t_steps"], base["y_steps"]
    st = base["stats"]
    assert ts[0] == 0.0 and ts[-1] == VDP_T_END
    assert ts.size == st[1] + 1 and st[0] == st[1] + st[2]
    np.testing.assert_array_equal(ys[-1], base["y"])
    k = np.arange(1, ts.size - 1)
    # one ulp before a step point: end (s ~ 0) of that step's polynomial;
    # one ulp after: start (s ~ -1) of the next step's polynomial
    t_out = np.sort(np.concatenate([np.nextafter(ts[k], -np.inf), np.nextafter(ts[k], np.inf)]))
    r = run(90, VDP_TH, VDP_Y0, VDP_T_END, 1e-6, VDP_SCALE, t_out, record=True)
    np.testing.assert_array_equal(r["t_steps"], ts)  # output does not steer steps
    want = np.repeat(ys[k], 2, axis=0)
    scale = np.abs(ys).max(axis=0)
    assert np.max(np.abs(r["y_out"] - want) / scale) < 1e-9


def test_dense_output_between_steps_is_accurate():
    t_out = np.linspace(0.0, LIN_T_END, 997)
    r = run(92, LIN_TH, LIN_Y0, LIN_T_END, 1e-9, np.ones(3), t_out)
    np.testing.assert_array_equal(r["y_out"][0], LIN_Y0)
    err = np.abs(r["y_out"] - tp.linear_exact(t_out, LIN_Y0, LIN_TH)).max()
    assert err < 2e-9


# ------------------------------------------------------------------ robustness


def test_guard_hit_stops_with_last_acceptable_state():
    r = run(FAULTY, faulty_th(y_guard=math.e**2), [1.0], 5.0, 1e-8, [1.0], record=True)
    assert r["status"] == R.GUARD
    assert 1.0 < r["t"] < 2.0 and r["y"][0] <= math.e**2
    assert abs(r["y"][0] / math.exp(r["t"]) - 1) < 1e-6
    assert r["t_steps"][-1] == r["t"]


def test_nan_rhs_stops_nonfinite_with_finite_state():
    t_nan = 1.5
    r = run(FAULTY, faulty_th(t_nan=t_nan), [1.0], 5.0, 1e-8, [1.0], t_out=[1.0, 2.0])
    assert r["status"] == R.NONFINITE
    assert t_nan - 1e-6 < r["t"] < t_nan
    assert abs(r["y"][0] / math.exp(r["t"]) - 1) < 1e-6
    assert r["n_out"] == 1 and np.isnan(r["y_out"][1]).all()


def test_max_steps_returns_partial_state():
    r = run(FAULTY, faulty_th(), [1.0], 10.0, 1e-8, [1.0], max_steps=5, record=True)
    assert r["status"] == R.MAX_STEPS
    assert r["stats"][0] == 5
    assert 0.0 < r["t"] < 10.0
    assert abs(r["y"][0] / math.exp(r["t"]) - 1) < 1e-6
    np.testing.assert_array_equal(r["y_steps"][-1], r["y"])


def test_unresolvable_jump_stops_step_too_small():
    r = run(FAULTY, faulty_th(t_jump=1.0, jump=1e20), [1.0], 2.0, 1e-8, [1.0], t_out=[0.5, 1.5])
    assert r["status"] == R.STEP_TOO_SMALL
    assert 1.0 - 1e-12 < r["t"] <= 1.0
    assert abs(r["y"][0] / math.exp(r["t"]) - 1) < 1e-6
    assert r["n_out"] == 1


def test_first_step_is_taken_as_given():
    r = run(92, LIN_TH, LIN_Y0, LIN_T_END, 1e-6, np.ones(3), record=True, first_step=1e-7)
    assert r["t_steps"][1] == 1e-7


def test_event_limit_stops_at_the_event():
    r = run(FAULTY, faulty_th(level=math.e), [1.0], 10.0, 1e-10, [1.0], t_out=[0.5, 3.0], max_events=1)
    assert r["status"] == R.EVENT_LIMIT
    assert abs(r["t"] - 1.0) < 1e-8 and abs(r["y"][0] - math.e) < 1e-9
    np.testing.assert_array_equal(r["ev_dir"], [1])
    assert r["n_out"] == 1


def test_events_off_and_max_step_respected():
    r = run(92, LIN_TH, LIN_Y0, LIN_T_END, 1e-6, np.ones(3), record=True, max_step=0.05, max_events=0)
    assert r["ev_t"].size == 0
    assert np.diff(r["t_steps"]).max() <= 0.05 * (1 + 1e-12)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(t_end=0.0),
        dict(rtol=0.0),
        dict(scale=np.ones(2)),
        dict(t_out=[2.0, 1.0]),
        dict(t_out=[11.0]),
        dict(max_step=0.0),
    ],
)
def test_invalid_input_is_reported(kwargs):
    args = dict(model=92, th=LIN_TH, y0=LIN_Y0, t_end=LIN_T_END, rtol=1e-6, scale=np.ones(3))
    args.update(kwargs)
    r = run(**args)
    assert r["status"] == R.INVALID_INPUT and r["t"] == 0.0
    np.testing.assert_array_equal(r["y"], LIN_Y0)


def test_unknown_model_refused_at_start():
    r = run(77, LIN_TH, LIN_Y0, 1.0, 1e-6, np.ones(3))
    assert r["status"] < 0 and r["t"] == 0.0 and r["stats"][1] == 0


def test_status_messages_cover_all_codes():
    codes = {
        v
        for k, v in vars(R).items()
        if k.isupper()
        and k
        in (
            "SUCCESS",
            "EVENT_LIMIT",
            "MAX_STEPS",
            "STEP_TOO_SMALL",
            "GUARD",
            "NEWTON_FAIL",
            "NONFINITE",
            "INVALID_INPUT",
        )
    }
    assert codes == set(R.STATUS_MESSAGES)


# ------------------------------------------------------------------ JIT cache freshness
def test_jitcache_deletes_stale_cache_when_a_source_changes(tmp_path):
    src = tmp_path / "src"
    cache = tmp_path / "__pycache__"
    src.mkdir()
    cache.mkdir()
    for f in ("core.py", "dispatch.py", "stz.py"):
        (src / f).write_text("x = 1\n")
    files = sorted(src.glob("*.py"))
    cached = [
        cache / n for n in ("core.radau5-100.py311.nbi", "core.radau5-100.py311.1.nbc", "dispatch.rhs-20.py311.nbi")
    ]
    other = cache / "units.f-3.py311.nbi"
    for f in cached + [other]:
        f.write_text("")
    stems = {"core", "dispatch"}
    assert _jitcache.refresh(cache, stems, _jitcache.source_hash(files)) == 3  # no stamp yet: stale
    assert not any(f.exists() for f in cached) and other.exists()
    for f in cached:
        f.write_text("")
    assert _jitcache.refresh(cache, stems, _jitcache.source_hash(files)) == 0  # unchanged sources: kept
    assert all(f.exists() for f in cached)
    (src / "stz.py").write_text("x = 2\n")  # a kernel edited
    assert _jitcache.refresh(cache, stems, _jitcache.source_hash(files)) == 3
    assert not any(f.exists() for f in cached)


_CACHED_PROGRAM = """
import pathlib, sys
sys.path.insert(0, {src!r})
import user
from stzlab import jitcache
if {fresh}:
    jitcache.ensure_fresh(jitcache.cached_dispatchers(user), files=sorted(pathlib.Path({src!r}).glob("*.py")))
print(user.f())
"""


def test_edited_inlined_kernel_reaches_cached_code(tmp_path):
    """A cached function inlining a kernel from another file: numba alone keeps the old machine
    code after the kernel is edited (second run); ensure_fresh makes the edit take effect."""
    (tmp_path / "kernel.py").write_text(
        "from numba.extending import register_jitable\n\n\n@register_jitable\ndef k():\n    return 1\n"
    )
    (tmp_path / "user.py").write_text(
        "from numba import njit\n\nfrom kernel import k\n\n\n@njit(cache=True)\ndef f():\n    return k()\n"
    )

    def run(fresh):
        code = _CACHED_PROGRAM.format(src=str(tmp_path), fresh=fresh)
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}  # in-tree cache: tmp_path
        return subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
        ).stdout.strip()

    assert run(True) == "1"
    (tmp_path / "kernel.py").write_text((tmp_path / "kernel.py").read_text().replace("return 1", "return 2"))
    assert run(False) == "1"  # numba's own check: stale (what jitcache exists for)
    assert run(True) == "2"


def test_jitcache_covers_every_source_of_the_compiled_code():
    """Every cached dispatcher of the integrator, and every kernel the dispatch reaches, lives in a
    file that the freshness hash covers; the cache directories are the package's own."""
    from stzlab.integrate import radau

    sources = {f.resolve() for f in radau.source_files()}
    disp = _jitcache.cached_dispatchers(radau.core, radau.dispatch, radau.linalg, radau.segment, radau.steps)
    names = {d.py_func.__name__ for d in disp}
    assert {"radau5", "rhs", "jac", "event", "guard", "lu_factor", "locate_event", "peak_events", "rates"} <= names
    for d in disp:
        assert pathlib.Path(d.py_func.__code__.co_filename).resolve() in sources
    for kernels in radau.dispatch.KERNELS.values():
        for k in kernels:
            assert pathlib.Path(inspect.getfile(k)).resolve() in sources, k


def test_the_package_dispatch_holds_only_the_models_and_the_test_build_is_a_copy():
    """The test problems are compiled only into the test build, whose step loop is the
    package's own source, byte for byte."""
    from stzlab.integrate import radau

    assert set(radau.dispatch.KERNELS) == {spec.model_id for spec in radau.dispatch.SPECS}
    assert not set(radau.dispatch.KERNELS) & set(tp.KERNELS)
    assert set(_kernels.KERNELS) == set(tp.KERNELS)
    for name in radau_testbuild.COPIED:
        assert (radau_testbuild.BUILD / name).read_bytes() == (radau.HERE / name).read_bytes(), name
