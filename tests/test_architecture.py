"""The import graph points one way (docs/architecture.md): a test that fails on a wrong arrow.

Each layer lists the stzlab layers it may import; anything else is an error. Third-party
heavy modules are banned where DESIGN.md keeps them out (no matplotlib or lmfit below
``fitting``; the model never needs pandas). Inside a layer the modules form no cycle either:
every import counts, also one inside a function (a cycle hidden behind a function-level
import is still a cycle).
"""

import ast
import graphlib
import pathlib
import subprocess
import sys

import pytest

PKG = pathlib.Path(__file__).resolve().parents[1] / "stzlab"

BASE = {"errors", "units", "jitcache", "parallel", "recordmeta", "reuse"}
INTEGRATE = {"integrate"}
#: layer -> stzlab layers it may import (besides itself)
ALLOWED = {
    "errors": set(),
    "units": {"errors"},
    "jitcache": set(),
    "parallel": set(),
    "recordmeta": set(),  # the typed table metadata every layer attaches and reads
    "reuse": set(),  # per-thread arrays reused from window to window
    "loading": BASE,
    "model": BASE,
    "data": BASE,
    "events": BASE,
    **{m: BASE | {"model", "loading"} | INTEGRATE for m in INTEGRATE},  # events build on integrate's output
    "fitting": BASE | {"model", "loading", "events"} | INTEGRATE,
    "explore": BASE | {"model", "loading", "events"} | INTEGRATE,
    "plot": BASE | {"data"},
    "testing": BASE,  # test helpers shipped with the package (synthetic records)
    "paper": BASE | {"model", "loading", "events", "data", "fitting", "explore", "plot"} | INTEGRATE,
}
#: layer -> third-party top-level modules it must not import
BANNED = {
    "errors": {"numpy", "pandas", "matplotlib", "lmfit"},
    "units": {"pandas", "matplotlib", "lmfit", "scipy", "numba"},
    "jitcache": {"numpy", "pandas", "matplotlib", "lmfit", "scipy"},
    "parallel": {"numpy", "pandas", "matplotlib", "lmfit", "scipy", "numba"},
    "recordmeta": {"numpy", "pandas", "matplotlib", "lmfit", "scipy", "numba"},
    "reuse": {"pandas", "matplotlib", "lmfit", "scipy", "numba"},
    "loading": {"pandas", "matplotlib", "lmfit"},
    "model": {"pandas", "matplotlib", "lmfit"},
    "data": {"matplotlib", "lmfit"},
    "events": {"matplotlib", "lmfit"},
    **{m: {"matplotlib", "lmfit"} for m in INTEGRATE},
    "fitting": {"matplotlib"},
    "explore": {"matplotlib"},
    "testing": {"matplotlib", "lmfit"},
}


def _imports(path, package):
    """Absolute names of everything ``path`` (a module of ``package``) imports."""
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = parts[: len(parts) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            out.add(mod)
            out |= {f"{mod}.{a.name}" for a in node.names}
    return out


def _layer(module):
    """Layer of an absolute stzlab module name: stzlab.events.detect -> events."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def _modules():
    for f in sorted(PKG.rglob("*.py")):
        rel = f.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        package = ".".join(parts[:-1])
        yield f, package, ".".join(parts if parts[-1] != "__init__" else parts[:-1])


def _wrong_arrows():
    wrong = []
    for path, package, module in _modules():
        layer = _layer(module)
        if layer is None or layer == "cli" or layer == "__main__":
            continue
        assert layer in ALLOWED, f"{path}: layer {layer!r} is not in the architecture table"
        for imp in _imports(path, package):
            top = imp.split(".")[0]
            if top == "stzlab":
                target = _layer(imp)
                if target in (None, layer, "__version__"):
                    continue
                if target not in ALLOWED[layer] and (PKG / target).exists() | (PKG / f"{target}.py").exists():
                    wrong.append(f"{path.relative_to(PKG.parent)} imports {imp}")
            elif top in BANNED.get(layer, ()):
                wrong.append(f"{path.relative_to(PKG.parent)} imports {imp}")
    return wrong


def test_dependencies_point_one_way():
    wrong = _wrong_arrows()
    assert not wrong, "\n".join(wrong)


def test_nothing_imports_paper_or_cli():
    for path, package, module in _modules():
        layer = _layer(module)
        if layer in ("paper", "cli", "__main__", None):
            continue
        bad = [i for i in _imports(path, package) if _layer(i) in ("paper", "cli") and i.startswith("stzlab.")]
        assert not bad, f"{path} imports {bad}"


def test_the_rule_can_fail(tmp_path, monkeypatch):
    bad = tmp_path / "stzlab" / "model"
    bad.mkdir(parents=True)
    (bad / "x.py").write_text("from ..data import read\nimport matplotlib\n")
    (tmp_path / "stzlab" / "data").mkdir()
    monkeypatch.setattr(sys.modules[__name__], "PKG", tmp_path / "stzlab")
    wrong = _wrong_arrows()
    assert any("imports stzlab.data" in w for w in wrong) and any("matplotlib" in w for w in wrong)


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_every_layer_exists(layer):
    assert (PKG / layer).is_dir() or (PKG / f"{layer}.py").is_file(), f"stale layer {layer!r} in the table"


def _targets(path, package, mods):
    """The stzlab modules ``path`` imports, anywhere in it (function bodies too): ``import a.b``
    points at the longest prefix that is a module; ``from pkg import name`` at ``pkg.name``
    when that is a module, else at ``pkg`` itself (its ``__init__``: a name defined there)."""

    def longest(name):
        parts = name.split(".")
        return next((".".join(parts[:k]) for k in range(len(parts), 0, -1) if ".".join(parts[:k]) in mods), None)

    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {longest(a.name) for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                mod = ".".join(parts[: len(parts) - node.level + 1] + ([node.module] if node.module else []))
            else:
                mod = node.module
            out |= {f"{mod}.{a.name}" if f"{mod}.{a.name}" in mods else longest(mod) for a in node.names}
    return out - {None}


def _module_graph():
    """{module: set of stzlab modules it imports} (:func:`_targets`). A package's ``__init__``
    counts as a module: a submodule that takes a name from its own package's ``__init__``
    while that ``__init__`` imports the submodule is a (package-level) loop like any other."""
    mods = {module: (path, package) for path, package, module in _modules()}
    return {module: _targets(path, package, mods) - {module} for module, (path, package) in mods.items()}


def _cycles(graph):
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    graph = _module_graph()
    cycles = _cycles(graph)
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)
    graphlib.TopologicalSorter(graph).prepare()  # an independent check: raises CycleError on a cycle


def test_the_cycle_check_can_fail(tmp_path, monkeypatch):
    pkg = tmp_path / "stzlab" / "events"
    pkg.mkdir(parents=True)
    (tmp_path / "stzlab" / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("from .a import f\n")
    (pkg / "a.py").write_text("from . import b\n\ndef f():\n    return b\n")
    (pkg / "b.py").write_text("def g():\n    from .a import f  # hidden in a function\n    return f\n")
    (pkg / "c.py").write_text("from .a import f\n")  # no cycle through c
    monkeypatch.setattr(sys.modules[__name__], "PKG", tmp_path / "stzlab")
    graph = _module_graph()
    assert graph["stzlab.events.b"] == {"stzlab.events.a"}
    assert _cycles(graph) == [["stzlab.events.a", "stzlab.events.b"]]
    with pytest.raises(graphlib.CycleError):
        graphlib.TopologicalSorter(graph).prepare()


def test_importing_the_integrator_loads_no_event_module():
    """``import stzlab.integrate`` loads no ``stzlab.events`` module (the detector's numba
    kernels cost seconds): the loaded set seen by ``-X importtime``, in a fresh interpreter."""
    run = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", "import stzlab.integrate"],
        capture_output=True,
        text=True,
        check=True,
    )
    loaded = {line.rsplit("|", 1)[-1].strip() for line in run.stderr.splitlines() if line.startswith("import time:")}
    assert "stzlab.integrate" in loaded
    assert not {m for m in loaded if m.startswith("stzlab.events")}


#: functions of explore/ allowed a ``.get(`` (a real mapping at a boundary, never a record): none
GET_ALLOWED = {}


class _GetCalls(ast.NodeVisitor):
    """Calls of an attribute named ``get``, each with its innermost enclosing function."""

    def __init__(self):
        self.stack, self.found = ["<module>"], []

    def visit_FunctionDef(self, node):
        self.stack.append(node.name)
        self.generic_visit(node)
        self.stack.pop()

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_Call(self, node):
        if isinstance(node.func, ast.Attribute) and node.func.attr == "get":
            self.found.append((node.lineno, self.stack[-1]))
        self.generic_visit(node)


def _get_calls(root):
    """'file:line in function' of every call of an attribute named ``get`` under ``root``
    outside the allowed functions (GET_ALLOWED)."""
    out = []
    for path in sorted(root.rglob("*.py")):
        visitor = _GetCalls()
        visitor.visit(ast.parse(path.read_text()))
        out += [
            f"{path.relative_to(root.parent)}:{line} in {fn}"
            for line, fn in visitor.found
            if fn not in GET_ALLOWED.get(path.name, ())
        ]
    return out


def test_explore_reads_records_by_attribute_not_dict_get():
    """Records in explore/ are typed (explore/records.py): no ``.get(`` on them; JSON is
    converted at the boundary (``from_json``)."""
    calls = _get_calls(PKG / "explore")
    assert not calls, "dict.get on records in explore/ (use a typed record): " + "; ".join(calls)


def test_the_get_check_can_fail(tmp_path):
    pkg = tmp_path / "explore"
    pkg.mkdir()
    (pkg / "x.py").write_text("def f(rec):\n    return rec.get('score', 0.0)\n")
    assert _get_calls(pkg) == ["explore/x.py:2 in f"]


#: the modules that define and attach the typed metadata records (issue 31: at most 3);
#: everything else reads them through ``record_meta`` / ``catalogue_meta``
ATTRS_MODULES = {"stzlab/recordmeta.py"}
ATTRS_LIMIT = 3


def _attrs_modules(roots):
    """{file: first line} of every module under ``roots`` that touches ``X.attrs`` (read,
    write or call), relative to the repository."""
    out = {}
    for root in roots:
        for path in sorted(root.rglob("*.py")) if root.is_dir() else []:
            lines = [
                n.lineno
                for n in ast.walk(ast.parse(path.read_text()))
                if isinstance(n, ast.Attribute) and n.attr == "attrs"
            ]
            if lines:
                out[path.relative_to(root.parent).as_posix()] = min(lines)
    return out


def test_attrs_touched_only_where_the_typed_metadata_is_defined():
    """``DataFrame.attrs`` is pandas' experimental, string-keyed store (``pd.concat`` drops
    it when tables differ): only the defining modules touch it; the package, the notebooks and
    the benchmarks read ``RecordMeta`` / ``CatalogueMeta`` attributes. Tests do not count
    (they may build a table with foreign attrs to check the accessors), but use the accessors."""
    root = PKG.parent
    found = _attrs_modules([PKG, root / "notebooks", root / "benchmarks"])
    assert len(ATTRS_MODULES) <= ATTRS_LIMIT
    extra = {f: line for f, line in found.items() if f not in ATTRS_MODULES}
    assert not extra, "'.attrs' outside the typed-metadata modules (use record_meta/catalogue_meta): " + "; ".join(
        f"{f}:{line}" for f, line in extra.items()
    )


def test_the_attrs_check_can_fail(tmp_path):
    pkg = tmp_path / "stzlab"
    pkg.mkdir()
    (pkg / "x.py").write_text("def f(table):\n    return table.attrs.get('units', {})\n")
    (pkg / "y.py").write_text("def g(attrs):\n    return attrs['units']\n")  # a parameter is not .attrs
    assert _attrs_modules([pkg]) == {"stzlab/x.py": 2}


def test_the_cycle_check_sees_package_level_loops(tmp_path, monkeypatch):
    """A submodule taking a name from its own package's ``__init__`` while that ``__init__``
    imports the submodule (plot/__init__ <-> plot/records, issue 31) is a loop."""
    pkg = tmp_path / "stzlab" / "plot"
    pkg.mkdir(parents=True)
    (tmp_path / "stzlab" / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("def helper():\n    pass\n\nfrom .records import figure\n")
    (pkg / "records.py").write_text("from . import helper\n\ndef figure():\n    return helper()\n")
    monkeypatch.setattr(sys.modules[__name__], "PKG", tmp_path / "stzlab")
    assert _cycles(_module_graph()) == [["stzlab.plot", "stzlab.plot.records"]]


def test_no_module_of_data_imports_data_itself():
    """``stzlab.data``'s ``__init__`` is the top of the package: its formats, reduction, xlook
    emulation, stores and writers never import from it (no arrow back up)."""
    graph = _module_graph()
    up = sorted(
        f"{m} imports stzlab.data"
        for m, targets in graph.items()
        if m.startswith("stzlab.data.") and "stzlab.data" in targets
    )
    assert not up, "; ".join(up)


#: modules and functions may be at most this long [lines]: rooms a newcomer can read
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 80
#: the compiled Radau step loop is one function by design (numba inlines its pieces)
FUNCTION_EXEMPT = {"stzlab/integrate/radau/core.py"}
#: no module is exempt from the size limit
SPLIT_PENDING = set()
#: no function is exempt beyond FUNCTION_EXEMPT
FUNCTION_PENDING = {}


def _sizes(root):
    """(modules over MAX_MODULE_LINES, functions over MAX_FUNCTION_LINES) under ``root``,
    as 'path: n lines' / 'path:line name: n lines', paths relative to root's parent."""
    modules, functions = [], []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root.parent).as_posix()
        text = path.read_text()
        n = len(text.splitlines())
        if n > MAX_MODULE_LINES and rel not in SPLIT_PENDING:
            modules.append(f"{rel}: {n} lines")
        if rel in FUNCTION_EXEMPT or rel in SPLIT_PENDING:
            continue
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                size = node.end_lineno - node.lineno + 1
                if size > MAX_FUNCTION_LINES and node.name not in FUNCTION_PENDING.get(rel, ()):
                    functions.append(f"{rel}:{node.lineno} {node.name}: {size} lines")
    return modules, functions


def test_no_module_over_400_lines_and_no_function_over_80():
    modules, functions = _sizes(PKG)
    assert not modules, "modules over 400 lines: " + "; ".join(modules)
    assert not functions, "functions over 80 lines: " + "; ".join(functions)


def test_the_size_check_can_fail(tmp_path):
    pkg = tmp_path / "stzlab"
    pkg.mkdir()
    (pkg / "long.py").write_text("x = 1\n" * 401)
    (pkg / "f.py").write_text("def f():\n" + "    x = 1\n" * 80)
    modules, functions = _sizes(pkg)
    assert modules == ["stzlab/long.py: 401 lines"] and functions == ["stzlab/f.py:1 f: 81 lines"]


def test_one_function_named_read_record():
    """``stzlab.data.read_record`` is the one reading path; the command line's and the
    report's wrappers are named for what they add (issue 31: three of that name)."""
    found = [
        f"{path.relative_to(PKG.parent)}"
        for path, _, _ in _modules()
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.FunctionDef) and node.name == "read_record"
    ]
    assert found == ["stzlab/data/__init__.py"] or found == ["stzlab/data/reading.py"], found
