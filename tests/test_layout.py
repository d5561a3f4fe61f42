"""The package's layout rules, checked on the source: tasks are thin (no task imports another, nothing but
`trn.run` imports a task), packages do not import each other in a loop, Hydra's job state is read in one
module and the plotting backend is set in one."""

from __future__ import annotations

import ast
import itertools
from pathlib import Path

PKG = Path(__file__).resolve().parent.parent / "trn"
# Files another change owns today; each line here is a rule not yet met there (remove it when it is).
PENDING: dict[str, str] = {}
PENDING_LOOPS = {("data", "world")}  # data/dem_sun.py, data/labels.py use world's shading and morphology


def _modules() -> dict[str, ast.Module]:
    return {str(p.relative_to(PKG)): ast.parse(p.read_text()) for p in sorted(PKG.rglob("*.py"))}


def _imports(tree: ast.Module) -> set[str]:
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
    return out


def test_tasks_are_imported_only_by_the_entry_point_and_not_by_each_other():
    for path, tree in _modules().items():
        if path in PENDING or path == "run.py":
            continue
        tasks = sorted(m for m in _imports(tree) if m == "trn.tasks" or m.startswith("trn.tasks."))
        assert not tasks, f"trn/{path} imports {tasks}: move what it needs out of tasks/"


def test_no_two_packages_import_each_other():
    edges = set()
    for path, tree in _modules().items():
        here = path.split("/")[0] if "/" in path else None
        for m in _imports(tree):
            parts = m.split(".")
            if here and parts[0] == "trn" and len(parts) > 1 and (PKG / parts[1]).is_dir() and parts[1] != here:
                edges.add((here, parts[1]))
    loops = {tuple(sorted(e)) for e in edges if e[::-1] in edges}
    assert loops <= PENDING_LOOPS, f"package loops: {sorted(loops - PENDING_LOOPS)}"


def test_hydra_job_state_and_the_plotting_backend_each_have_one_home():
    sources = {str(p.relative_to(PKG)): p.read_text() for p in sorted(PKG.rglob("*.py"))}
    hydra = sorted(p for p, s in sources.items() if "HydraConfig.get(" in s and p not in PENDING)
    backend = sorted(p for p, s in sources.items() if "matplotlib.use(" in s)
    assert hydra == ["config.py"] and backend == ["run.py"], (hydra, backend)


def test_each_constant_is_defined_once():
    names = ("MOON_GEOGRAPHIC", "PARENT_TAG", "R_MOON")
    where = {n: [] for n in names}
    for path, tree in _modules().items():
        for node in tree.body:
            targets = node.targets if isinstance(node, ast.Assign) else []
            for t in itertools.chain.from_iterable(e.elts if isinstance(e, ast.Tuple) else [e] for e in targets):
                if isinstance(t, ast.Name) and t.id in where:
                    where[t.id].append(path)
    assert where["PARENT_TAG"] == ["tracking/store.py"] and where["R_MOON"] == ["geo/constants.py"]
    assert "geo/constants.py" in where["MOON_GEOGRAPHIC"]
    assert set(where["MOON_GEOGRAPHIC"]) <= {"geo/constants.py", "world/tiles.py"}  # world/: pending its owner
