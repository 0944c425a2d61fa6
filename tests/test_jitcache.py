"""``stzlab.jitcache.skip_blas_probe``: a process that loads the detector's cached kernels
never imports scipy.linalg (numba's start-up BLAS probe is refused), and compiled code
that does need BLAS still gets it afterwards.

Each check runs in a fresh interpreter: whether numba's target is loaded, and what it
imported, is per process.
"""

import json
import subprocess
import sys

import numpy as np

PROBE = r"""
import json, sys
import numpy as np
from stzlab.events import _kernels
t = np.arange(6.0)
w = np.array([1.0, 2.0, 4.0, 8.0, 16.0, 32.0])
cum = _kernels.running_integral(_kernels.readonly(t), _kernels.readonly(w), 0.0)
out = {"cum": [float(x) for x in cum], "linalg_after_kernel": "scipy.linalg" in sys.modules}
out["full_refresh"] = "numba.np.arraymath" in sys.modules  # what numba's full target refresh imports
from numba.core import entrypoints
out["extensions_scanned"] = entrypoints._already_initialized
if sys.argv[1] == "dot":
    import numba
    @numba.njit
    def dot(a, b):
        return np.dot(a, b)
    out["dot"] = float(dot(np.array([1.0, 2.0, 3.0]), np.array([4.0, 5.0, 6.0])))
    out["linalg_after_dot"] = "scipy.linalg.cython_blas" in sys.modules
    out["extensions_after_dot"] = entrypoints._already_initialized
    out["finder_left"] = any(type(f).__module__ == "stzlab.jitcache" for f in sys.meta_path)
print(json.dumps(out))
"""


def _probe(mode):
    run = subprocess.run([sys.executable, "-c", PROBE, mode], capture_output=True, text=True, check=True)
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_cached_detector_kernels_load_without_scipy_linalg():
    out = _probe("plain")
    assert out["linalg_after_kernel"] is False
    # the kernel still computes: trapezoid integral of w over t, against numpy's
    w = np.array([1.0, 2.0, 4.0, 8.0, 16.0, 32.0])
    expected = np.concatenate(([0.0], np.cumsum(0.5 * (w[1:] + w[:-1]))))
    np.testing.assert_allclose(out["cum"][-1], expected[-1], rtol=1e-12)


def test_blas_still_available_to_code_compiled_later():
    out = _probe("dot")
    assert out["dot"] == 32.0  # 1*4 + 2*5 + 3*6
    assert out["linalg_after_dot"] is True  # np.dot asked scipy for BLAS itself
    assert out["finder_left"] is False  # the finder stepped aside once numba's probe had run
    assert out["extensions_after_dot"] is True  # a dispatcher of ours skips it; others do not


def test_cached_kernels_load_without_the_full_numba_refresh():
    _probe("plain")  # the first process may compile (cold cache): that refreshes everything
    out = _probe("plain")
    assert out["full_refresh"] is False
    w = np.array([1.0, 2.0, 4.0, 8.0, 16.0, 32.0])
    np.testing.assert_allclose(out["cum"], np.concatenate(([0.0], np.cumsum(0.5 * (w[1:] + w[:-1])))), rtol=1e-12)


def test_a_failed_light_load_is_redone_the_ordinary_way():
    from stzlab.jitcache import _LightLoad

    class Cache:
        def _load_overload(self, sig, target_context):
            raise RuntimeError("symbol not found")

        def load_overload(self, sig, target_context):
            return ("ordinary", sig)

    assert _LightLoad(Cache())("sig", None) == ("ordinary", "sig")


def test_cached_kernels_load_without_the_extension_scan():
    """A warm process never runs numba's scan of every installed distribution for
    extensions (~0.08 CPU-s of ``stzlab events``' serial start-up)."""
    _probe("plain")
    assert _probe("plain")["extensions_scanned"] is False


def test_a_light_load_that_misses_scans_the_extensions_before_numba_compiles(monkeypatch):
    from numba.core import entrypoints

    from stzlab.jitcache import _LightLoad

    calls = []
    monkeypatch.setattr(entrypoints, "init_all", lambda: calls.append("scan"))

    class Cache:
        def _load_overload(self, sig, target_context):
            return None  # not in the cache: numba compiles

        def load_overload(self, sig, target_context):
            calls.append("ordinary")

    _LightLoad(Cache())("sig", None)
    assert calls == ["scan", "ordinary"]
