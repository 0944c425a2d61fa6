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

BASE = {"errors", "units", "jitcache", "parallel"}
INTEGRATE = {"integrate"}
#: layer -> stzlab layers it may import (besides itself)
ALLOWED = {
    "errors": set(),
    "units": {"errors"},
    "jitcache": set(),
    "parallel": set(),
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


def _module_graph():
    """{module: set of stzlab modules it imports} over every Import/ImportFrom anywhere in
    each file (function bodies too); ``from pkg import name`` points at ``pkg.name`` when that
    is a module, else at ``pkg``. A module's own ancestor packages are left out: a package's
    ``__init__`` importing its modules, which import siblings through it, is how packages work."""
    mods = {module: (path, package) for path, package, module in _modules()}
    graph = {}
    for module, (path, package) in mods.items():
        targets = set()
        for imp in _imports(path, package):
            parts = imp.split(".")
            # the longest prefix that is one of our modules (stzlab.events.detect.merge -> ...detect)
            hit = next((".".join(parts[:k]) for k in range(len(parts), 0, -1) if ".".join(parts[:k]) in mods), None)
            if hit and hit != module and not module.startswith(hit + "."):
                targets.add(hit)
        graph[module] = targets
    return graph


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
    run = subprocess.run([sys.executable, "-X", "importtime", "-c", "import stzlab.integrate"],
                         capture_output=True, text=True, check=True)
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
        out += [f"{path.relative_to(root.parent)}:{line} in {fn}" for line, fn in visitor.found
                if fn not in GET_ALLOWED.get(path.name, ())]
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
