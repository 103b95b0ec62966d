"""The package's shape: no import cycle, no module over 400 lines, the core without pxr."""
import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "kinskel_usd"


def _module_name(path):
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports():
    """Module -> the package modules it imports (anywhere in it, at import time or later)."""
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found.update(a.name for a in node.names if a.name in modules)
            elif isinstance(node, ast.ImportFrom):
                base = package
                for _ in range(node.level - 1):
                    base = base.rpartition(".")[0]
                target = (f"{base}.{node.module}" if node.module else base) if node.level else node.module
                for alias in node.names:
                    if f"{target}.{alias.name}" in modules:
                        found.add(f"{target}.{alias.name}")
                    elif target in modules:
                        found.add(target)
        graph[name] = found - {name}
    return graph


def _cycles(graph):
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle_among_the_package_modules():
    graph = _imports()
    assert "kinskel_usd.usd.query" in graph["kinskel_usd.usd.read"]
    assert _cycles(graph) == []


def test_no_module_over_400_lines():
    sizes = {str(p.relative_to(PACKAGE)): len(p.read_text().splitlines()) for p in PACKAGE.rglob("*.py")}
    assert {p: n for p, n in sizes.items() if n > 400} == {}


def test_only_the_usd_package_imports_pxr():
    graph_users = []
    for path in PACKAGE.rglob("*.py"):
        if path.relative_to(PACKAGE).parts[0] == "usd":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            if any(n == "pxr" or n.startswith("pxr.") for n in names):
                graph_users.append(str(path.relative_to(PACKAGE)))
    assert graph_users == []


BLOCK_PXR = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name == "pxr" or name.startswith("pxr."):
            raise ImportError("pxr is blocked in this test")
sys.meta_path.insert(0, Block())
"""


def test_the_core_and_the_rig_runner_run_without_pxr(tmp_path):
    script = BLOCK_PXR + f"""
import importlib, pkgutil, json
import numpy as np
import kinskel_usd
for sub in ("geometry", "motion", "pipeline"):
    package = importlib.import_module("kinskel_usd." + sub)
    for module in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
        importlib.import_module(module.name)
from kinskel_usd.options import RigOptions
from kinskel_usd.pipeline.rig import rig_mesh
from kinskel_usd.sample import sample_humanoid
mesh, markers, truth = sample_humanoid()
rig = rig_mesh(mesh, markers, options=RigOptions(cache_dir={str(tmp_path)!r}))
worst = max(np.linalg.norm(p - truth[n]) for n, p in zip(rig.marker_names, rig.skeleton.positions))
print(json.dumps({{"joints": len(rig.skeleton.names), "worst": float(worst),
                  "pxr": "pxr" in sys.modules, "cache": rig.report.cache}}))
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    import json

    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["joints"] == 19 and not result["pxr"] and result["cache"] == "miss"
    assert result["worst"] < 0.05  # metres, on a 1.8 m humanoid


def test_usd_use_registers_the_schema_without_kinskel_usd_having_loaded_pxr():
    script = """
import sys
import kinskel_usd
assert "pxr" not in sys.modules, "import kinskel_usd loaded pxr"
assert "kinskel_usd.api" not in sys.modules
kinskel_usd.BadInputError
assert "pxr" not in sys.modules
import kinskel_usd.usd
from pxr import Usd
assert Usd.SchemaRegistry().FindAppliedAPIPrimDefinition("KinskelJointMarkerAPI") is not None
assert callable(kinskel_usd.rig)
print("ok")
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr[-2000:]
