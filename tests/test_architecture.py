"""The import graph points one way (docs/architecture.md): a test that fails on a wrong arrow."""

import ast
import pathlib

PKG = pathlib.Path(__file__).resolve().parents[1] / "stzlab"

#: module -> stzlab modules it must not import (prefix match), and third-party modules it must not import
RULES = {
    "units": ({"stzlab."}, {"matplotlib", "lmfit", "pandas", "scipy", "numba"}),
    "errors": ({"stzlab."}, {"matplotlib", "lmfit", "numpy"}),
    "params": ({"stzlab.solve", "stzlab.io", "stzlab.events", "stzlab.fit", "stzlab.plot", "stzlab.model"},
               {"matplotlib", "lmfit"}),
    "loading": ({"stzlab.solve", "stzlab.io", "stzlab.model", "stzlab.fit", "stzlab.plot"}, {"matplotlib", "lmfit"}),
    "model": ({"stzlab.solve", "stzlab.io", "stzlab.events", "stzlab.fit", "stzlab.plot", "stzlab.reduce",
               "stzlab.cli", "stzlab.scenes", "stzlab.calibrate", "stzlab.sweep"}, {"matplotlib", "lmfit", "pandas"}),
    "integrate": ({"stzlab.io", "stzlab.events", "stzlab.fit", "stzlab.plot", "stzlab.cli", "stzlab.scenes"},
              {"matplotlib", "lmfit"}),
    "io": ({"stzlab.solve", "stzlab.model", "stzlab.events", "stzlab.fit", "stzlab.plot", "stzlab.cli"},
           {"matplotlib", "lmfit"}),
    "reduce": ({"stzlab.solve", "stzlab.model", "stzlab.events", "stzlab.fit", "stzlab.plot"}, {"matplotlib", "lmfit"}),
    "events": ({"stzlab.solve", "stzlab.model", "stzlab.fit", "stzlab.plot", "stzlab.io"}, {"matplotlib", "lmfit"}),
}


def _imports(path, package):
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
                out.add(mod)
                out |= {f"{mod}.{a.name}" for a in node.names}
            else:
                out.add(node.module)
    return out


def _modules(name):
    target = PKG / name
    files = sorted(target.rglob("*.py")) if target.is_dir() else [PKG / f"{name}.py"]
    for f in files:
        rel = f.relative_to(PKG.parent).with_suffix("")
        package = ".".join(rel.parts[:-1]) if f.name != "__init__.py" else ".".join(rel.parts[:-1])
        yield f, package


def test_dependencies_point_one_way():
    wrong = []
    for name, (banned_internal, banned_external) in RULES.items():
        for path, package in _modules(name):
            for imp in _imports(path, package):
                if any(imp == b.rstrip(".") or imp.startswith(b if b.endswith(".") else b + ".") or imp == b
                       for b in banned_internal):
                    wrong.append(f"{path.relative_to(PKG.parent)} imports {imp}")
                if imp.split(".")[0] in banned_external:
                    wrong.append(f"{path.relative_to(PKG.parent)} imports {imp}")
    assert not wrong, "\n".join(wrong)


def test_the_rule_can_fail(tmp_path):
    bad = tmp_path / "stzlab" / "model"
    bad.mkdir(parents=True)
    f = bad / "x.py"
    f.write_text("from ..io import read\nimport matplotlib\n")
    imps = _imports(f, "stzlab.model")
    assert "stzlab.io" in imps and "matplotlib" in imps
