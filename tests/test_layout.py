"""The package's floors: sim <- agents <- runs <- analysis; imports point down only."""

import ast
import subprocess
import sys
from pathlib import Path

import cep

FLOORS = ["sim", "agents", "runs", "analysis"]
PACKAGE = Path(cep.__file__).parent


def imported_floors(path: Path) -> set[str]:
    """The floors a module imports from (absolute ``cep.<floor>`` imports, at any depth of the file)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            parts = name.split(".")
            if parts[0] == "cep" and len(parts) > 1 and parts[1] in FLOORS:
                found.add(parts[1])
    return found


def test_every_module_lives_on_a_floor_or_is_a_thin_entry_point():
    top = {p.stem for p in PACKAGE.glob("*.py")}
    assert top == {"__init__", "train", "evaluate", "rollout", "train_pursuers"}  # the python -m commands, no aliases
    for name in top - {"__init__"}:
        assert len((PACKAGE / f"{name}.py").read_text().splitlines()) <= 12, f"cep/{name}.py is more than an entry"


def test_imports_point_down_only():
    upward = []
    for i, floor in enumerate(FLOORS):
        for path in (PACKAGE / floor).rglob("*.py"):
            for other in imported_floors(path):
                if FLOORS.index(other) > i:
                    upward.append(f"{path.relative_to(PACKAGE)} imports cep.{other}")
    assert not upward, upward


def test_the_check_sees_an_upward_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import numpy\ndef f():\n    from cep.runs.config import TrainRun\n")
    assert imported_floors(bad) == {"runs"}


def test_the_simulator_loads_neither_torch_nor_hydra():
    code = ("import sys, gymnasium as gym, cep.sim, cep\n"
            "env = gym.make(cep.ENV_ID); env.reset(seed=0); env.step(env.action_space.sample())\n"
            "print(sorted(m for m in ('torch', 'hydra', 'omegaconf', 'stable_baselines3') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "[]"


def test_only_the_config_modules_import_hydra_or_omegaconf_and_only_the_command_line_its_internals():
    offenders, internals = [], []
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [node.module] if isinstance(node, ast.ImportFrom) and node.module else \
                [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if any(n.split(".")[0] in ("hydra", "omegaconf") for n in names):
                offenders.append(str(path.relative_to(PACKAGE)))
            if any(n.startswith("hydra._internal") for n in names):
                internals.append(str(path.relative_to(PACKAGE)))
    assert set(offenders) == {"runs/config.py", "runs/groups.py", "runs/typed_config.py", "runs/run_files.py",
                              "runs/command_line.py"}, offenders
    assert set(internals) == {"runs/command_line.py"}, internals


def test_the_hydra_the_command_line_is_built_on_is_in_the_range_it_supports():
    import tomllib
    from importlib.metadata import version

    from packaging.specifiers import SpecifierSet

    pinned = [d for d in tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())["project"]["dependencies"]
              if d.startswith("hydra-core")]
    assert pinned == ["hydra-core>=1.3.2,<1.4"]  # hydra._internal's API as command_line.py uses it
    assert version("hydra-core") in SpecifierSet(pinned[0].removeprefix("hydra-core"))


def test_every_package_of_cep_ships_in_the_wheel(root):
    import tomllib

    listed = set(tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(PACKAGE.parent).parts) for p in PACKAGE.rglob("__init__.py")}
    assert found | {"cep.conf"} == listed


def test_the_public_surface_is_cep_all_loaded_lazily():
    import subprocess
    import sys

    probe = ("import sys, cep\n"
             "print([m for m in ('torch', 'stable_baselines3', 'pymunk', 'numba') if m in sys.modules])\n"
             "print(sorted(cep.__all__))\n"
             "print(cep.SR2L.__module__, cep.Planner.__module__, cep.load_policy.__module__)")
    heavy, names, modules = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                                           check=True).stdout.splitlines()
    assert heavy == "[]"  # import cep loads none of the heavy libraries
    for name in ("ENV_ID", "parallel_env", "ConfinementEscapeEnv", "Planner", "PursuitStrategy", "SR2L", "Scaffold",
                 "load_policy"):
        assert f"'{name}'" in names
    assert modules == "cep.agents.sr2l cep.agents.planner.base cep.agents.policies"
    import cep

    internal = ("sim", "agents", "runs", "analysis", "conf", "evaluate", "train", "rollout", "train_pursuers")
    assert not [n for n in vars(cep) if not n.startswith("_") and n not in cep.__all__ and n not in internal]


def import_graph() -> dict[str, set[str]]:
    """cep's modules -> the cep modules each imports, at any depth of the file (a lazy import is still a dependency),
    leaving out imports for type checking only and a module's import of its own parent package."""
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    graph = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text())
        typing_only = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If)
                       and getattr(node.test, "id", None) == "TYPE_CHECKING" for n in ast.walk(node)}
        found = set()
        for node in ast.walk(tree):
            if id(node) in typing_only:
                continue
            if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("cep"):
                found |= {f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module
                          for a in node.names}
            elif isinstance(node, ast.Import):
                found |= {a.name for a in node.names if a.name.startswith("cep")}
        graph[name] = {d for d in found if d in modules and d != name and not name.startswith(d + ".")}
    return graph


def import_circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The circles of ``graph``: its strongly connected parts of more than one module (Tarjan's algorithm)."""
    index, low, stack, on_stack, circles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            part = []
            while not part or part[-1] != v:
                part.append(stack.pop())
                on_stack.discard(part[-1])
            if len(part) > 1:
                circles.append(sorted(part))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return circles


def test_no_module_of_cep_imports_itself_in_a_circle_lazy_imports_included():
    assert import_circles(import_graph()) == []
    assert import_circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]  # the check sees one
