"""stzlab.model.steady: its compiled scans are cached on disk, so a fresh process with a
warm cache loads them and compiles nothing (numba's dispatcher statistics are the truth:
``stats.cache_misses`` counts compilations whose result could not be loaded)."""

import json
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

PROBE = """
import json
from stzlab.model import presets, steady, stz
th = stz.pack(presets.load_params(), 8e6, 5e-6)
state = steady.sliding_state(th)
out = {}
for d in (steady._friction_at_rate, steady._chi_residuals):
    out[d.__name__] = dict(hits=sum(d.stats.cache_hits.values()), misses=sum(d.stats.cache_misses.values()),
                           cached=bool(d.stats.cache_path))
out["state"] = list(state)
print(json.dumps(out))
"""


def _probe(cache_dir=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = str(cache_dir)
    run = subprocess.run(
        [sys.executable, "-c", PROBE], check=False, env=env, capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_second_fresh_process_loads_the_steady_scans_from_the_cache():
    """The project's own cache, warmed by this process: a fresh process compiles nothing."""
    from stzlab.model import presets, steady, stz

    first = {"state": list(steady.sliding_state(stz.pack(presets.load_params(), 8e6, 5e-6)))}
    second = _probe()
    for name in ("_friction_at_rate", "_chi_residuals"):
        assert second[name]["misses"] == 0, f"{name} was compiled again in a fresh process"
        assert second[name]["hits"] >= 1, f"{name} was not loaded from the cache"
    assert second["state"] == first["state"]


@pytest.mark.slow
def test_fresh_process_with_warm_cache_compiles_nothing(tmp_path):
    """From an empty cache directory: the first process compiles, the second only loads."""
    cold = _probe(tmp_path)
    warm = _probe(tmp_path)
    for name in ("_friction_at_rate", "_chi_residuals"):
        assert cold[name]["cached"], f"{name} is not cached on disk"
        assert cold[name]["misses"] >= 1, "an empty cache must compile"
        assert warm[name]["misses"] == 0, f"{name} was compiled again in a fresh process"
        assert warm[name]["hits"] >= 1, f"{name} was not loaded from the cache"
    assert warm["state"] == cold["state"]  # the loaded code gives the compiled code's answer


def test_every_compiled_kernel_of_the_package_is_cached():
    """Every numba dispatcher stzlab defines (not inlined into another) keeps its machine
    code on disk: a new one with ``cache=False`` turns this red."""
    import importlib
    import pkgutil

    from numba.core.dispatcher import Dispatcher

    import stzlab

    uncached = []
    for mod in pkgutil.walk_packages(stzlab.__path__, "stzlab."):
        if not any(part in mod.name for part in (".model", ".integrate", ".events")):
            continue
        m = importlib.import_module(mod.name)
        for obj in vars(m).values():
            own = isinstance(obj, Dispatcher) and obj.__module__ == m.__name__
            if own and obj.targetoptions.get("inline", "never") == "never" and not obj.stats.cache_path:
                uncached.append(f"{m.__name__}.{obj.__name__}")
    assert not uncached, f"compiled without cache=True: {uncached}"
