"""A compiled copy of the integrator whose dispatch holds the test problems.

The package's dispatch (``stzlab.integrate.radau.dispatch``) compiles only the friction models.
The integrator's tests need van der Pol, Robertson and the linear and fault-injection problems
(tests/integrate/radau_testproblems.py, ids 90-93) inside the same compiled step loop, so :func:`load`
puts a copy of the integrator's sources (``core``, ``interface``, ``steps``, ``linalg``, ``constants``,
byte for byte) next to a ``dispatch`` over the test problems (tests/integrate/radau_testdispatch.py) in
``build/radau_testbuild/`` and imports it as the package ``stzlab_radau_testbuild``. The copy has
its own source files, so numba caches it on disk beside them, apart from the package's cache,
and :func:`stzlab.jitcache.ensure_fresh` keeps that cache consistent with every file feeding
it. A file is rewritten only when its content changed (its mtime is numba's cache key).
"""

import importlib.util
import os
import pathlib
import sys

from stzlab import jitcache
from stzlab.integrate import radau

HERE = pathlib.Path(__file__).resolve().parent
BUILD = HERE.parents[1] / "build" / "radau_testbuild"
NAME = "stzlab_radau_testbuild"
COPIED = ("core.py", "interface.py", "steps.py", "linalg.py", "constants.py")


def _sources():
    """{file name in the build: its source}."""
    src = {name: radau.HERE / name for name in COPIED}
    src["dispatch.py"] = HERE / "radau_testdispatch.py"
    src["testproblems.py"] = HERE / "radau_testproblems.py"
    return src


def _put(path, data):
    if path.exists() and path.read_bytes() == data:
        return
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)  # atomic: parallel test workers may build at once


def load():
    """The test build as a package with modules ``core``, ``interface``, ``dispatch``, ``testproblems``,
    ``steps``, ``linalg``, ``constants`` (``core.radau5(model_id, ...)`` as in the package)."""
    if NAME in sys.modules:
        return sys.modules[NAME]
    BUILD.mkdir(parents=True, exist_ok=True)
    _put(
        BUILD / "__init__.py", b'"""Test build of the integrator (tests/integrate/radau_testbuild.py); generated."""\n'
    )
    for name, src in _sources().items():
        _put(BUILD / name, src.read_bytes())
    spec = importlib.util.spec_from_file_location(NAME, BUILD / "__init__.py", submodule_search_locations=[str(BUILD)])
    pkg = importlib.util.module_from_spec(spec)
    sys.modules[NAME] = pkg
    spec.loader.exec_module(pkg)
    mods = {
        m: importlib.import_module(f"{NAME}.{m}")
        for m in ("constants", "linalg", "testproblems", "dispatch", "steps", "interface", "core")
    }
    feeding = sorted(BUILD.glob("*.py")) + [radau.HERE / "dispatch.py"]
    jitcache.ensure_fresh(jitcache.cached_dispatchers(*mods.values()), feeding)
    for m, mod in mods.items():
        setattr(pkg, m, mod)
    return pkg
