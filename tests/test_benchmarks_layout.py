"""The shape of kac_gym/benchmarks (docs/ARCHITECTURE.md): stages, route, sizes, one atomic writer."""

import ast
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "kac_gym" / "benchmarks"

#: the modules of ``kac-bench cartpole``'s data path, in the order it enters them
CARTPOLE_ROUTE = ["cli", "option_checks", "protocols.cartpole", "execution", "env_args", "store", "statistics",
                  "plots", "text_table", "csv_checks", "bounded_read", "interrupts"]


def _modules() -> dict[str, Path]:
    """``kac_gym.benchmarks`` module names (relative, dotted) -> file."""
    found = {}
    for path in sorted(BENCH.rglob("*.py")):
        rel = path.relative_to(BENCH).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


def _imports(path: Path, modules) -> set[str]:
    """The ``kac_gym.benchmarks`` modules a file imports, at any depth (not TYPE_CHECKING-only)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(n) for n in ast.walk(node)}
    prefix = "kac_gym.benchmarks"
    candidates = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith(prefix):
            base = node.module[len(prefix):].lstrip(".")
            candidates.add(base)  # "from kac_gym.benchmarks.protocols import cartpole" names a module
            candidates |= {f"{base}.{alias.name}".lstrip(".") for alias in node.names}
        elif isinstance(node, ast.Import):
            candidates |= {a.name[len(prefix):].lstrip(".") for a in node.names
                           if a.name.startswith(prefix + ".")}
    return candidates & set(modules) - {""}


def test_no_module_under_30_lines_except_package_plumbing():
    small = {name: len(path.read_text().splitlines()) for name, path in _modules().items()
             if path.name not in ("__init__.py", "__main__.py")
             and len(path.read_text().splitlines()) < 30}
    assert small == {}


def test_import_graph_has_no_cycle():
    modules = _modules()
    graph = {name: _imports(path, modules) - {name}
             for name, path in modules.items()}
    state = {}

    def visit(node, stack):
        state[node] = "open"
        for nxt in graph[node]:
            if state.get(nxt) == "open":
                pytest.fail("import cycle: " + " -> ".join([*stack, node, nxt]))
            if nxt not in state:
                visit(nxt, [*stack, node])
        state[node] = "done"

    for name in graph:
        if name not in state:
            visit(name, [])


def test_route_modules_import_only_later_stages():
    """The data path reads top-down: a route module never imports one before it."""
    modules = _modules()
    for i, name in enumerate(CARTPOLE_ROUTE):
        assert not _imports(modules[name], modules) & set(CARTPOLE_ROUTE[:i]), name


def test_one_atomic_writer():
    """Only kac_gym/atomic_write.py renames a file over another."""
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "kac_gym").rglob("*.py")
                 if p.name != "atomic_write.py"
                 and any(call in p.read_text() for call in ("os.replace(", "os.rename(", ".rename("))]
    assert offenders == []


@pytest.mark.slow
def test_cartpole_command_loads_only_its_route(tmp_path):
    """``kac-bench cartpole`` (plots included) imports exactly the route modules of kac_gym.benchmarks."""
    pytest.importorskip("matplotlib")
    code = (
        "import json, sys\n"
        "from kac_gym.benchmarks.cli import main\n"
        f"rc = main(['cartpole', '--runs', '2', '--max-trials', '3', '--workers', '1', "
        f"'--quiet', '--out', {str(tmp_path)!r}])\n"
        "mods = sorted(m for m in sys.modules if m.startswith('kac_gym.benchmarks.'))\n"
        "print(json.dumps([rc, mods]))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, timeout=600)
    assert proc.returncode == 0, proc.stderr
    rc, loaded = json.loads(proc.stdout.strip().splitlines()[-1])
    assert rc == 0
    loaded = {m.removeprefix("kac_gym.benchmarks.") for m in loaded} - {"protocols"}
    assert loaded == set(CARTPOLE_ROUTE)
    assert (tmp_path / "cartpole_trials_to_success.png").exists()


def _documented_files() -> set[str]:
    """The files of the package tree in docs/ARCHITECTURE.md (paths under kac_gym/)."""
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8")
    block = text.split("```\nkac_gym/\n", 1)[1].split("```", 1)[0]
    files, folders = set(), []
    for line in block.splitlines():
        indent = (len(line) - len(line.lstrip())) // 2
        folders = folders[: indent - 1]
        if line.split()[0].endswith("/"):
            folders.append(line.split()[0].rstrip("/"))
            continue
        names = re.match(r"\s*((?:[\w.]+\.(?:py|toml)(?: / )?)+)", line).group(1)
        files |= {"/".join([*folders, name]) for name in names.split(" / ")}
    return files


def test_architecture_doc_lists_every_file():
    """docs/ARCHITECTURE.md's tree matches kac_gym/ (it drifted once: a module that did not exist)."""
    package = ROOT / "kac_gym"
    real = {str(p.relative_to(package)) for p in package.rglob("*")
            if p.suffix in (".py", ".toml") and "__pycache__" not in p.parts}
    assert _documented_files() == real


def test_a_new_protocol_is_one_module_plus_its_registration(tmp_path, monkeypatch, capsys):
    """tests/toy_protocol.py, registered as ``toy``, runs end to end, resumes and plots (nothing)."""
    import toy_protocol
    from bench_helpers import read, run_cli, usage_error

    from kac_gym.benchmarks import protocols

    monkeypatch.setitem(sys.modules, "kac_gym.benchmarks.protocols.toy", toy_protocol)
    monkeypatch.setitem(protocols.TABLES, "toy", "a toy protocol")
    args = ["toy", "--runs", 2, "--steps", 300, "--workers", 1, "--quiet", "--out", tmp_path]
    assert run_cli(*args) == 0
    runs = read(tmp_path, "toy_runs.csv")
    assert list(runs["algo"]) == ["ac", "ac"] and (runs["env_steps"] == 300).all()
    assert list(read(tmp_path, "toy_summary.csv").columns) == ["algo", "episodes"]
    before = (tmp_path / "toy_runs.csv").read_text()
    assert run_cli(*args) == 0                       # resume: nothing to run
    assert (tmp_path / "toy_runs.csv").read_text() == before
    assert "no kac-bench CSVs to plot" in usage_error(capsys, "plot", tmp_path, "--quiet")
    assert toy_protocol.PLOT_CALLS == [tmp_path]    # kac-bench plot asked the new protocol too


# ----------------------------------------------------------------------------- kernels and import rules

PACKAGE = ROOT / "kac_gym"


def _package_modules() -> dict[str, Path]:
    """Every ``kac_gym`` module (dotted name) -> file."""
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


def _package_imports(path: Path) -> set[str]:
    """The ``kac_gym`` modules / names a file imports, at any depth (dotted, as written)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("kac_gym"):
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names |= {a.name for a in node.names if a.name.startswith("kac_gym")}
    return names


def _documented_import_rules() -> dict[str, list[str]]:
    """docs/ARCHITECTURE.md's table "Import rules": a layer's modules -> the prefixes they may import."""
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8")
    table = text.split("## Import rules", 1)[1].split("\n\n", 2)[1]
    rules = {}
    for line in table.splitlines()[2:]:
        layer, allowed = (cell.strip() for cell in line.strip("|").split("|"))
        targets = [] if allowed.startswith("nothing") else re.findall(r"`([\w./]+)`", allowed.split(";")[0])
        for name in re.findall(r"`([\w./]+)`", layer):
            rules[name] = ["kac_gym." + t.strip("/").replace("/", ".").removesuffix(".py") for t in targets]
    return rules


def _layer_of(module: str, rules) -> str | None:
    """The most specific documented layer holding ``module``."""
    best = None
    for layer in rules:
        prefix = ("kac_gym." + layer.strip("/").replace("/", ".").removesuffix(".py")).removesuffix(".__init__")
        if module == prefix or module.startswith(prefix + "."):
            if best is None or len(layer) > len(best):
                best = layer
    return best


def test_import_rules_of_the_architecture_doc_hold():
    """Every module's kac_gym imports are allowed by the layer table of docs/ARCHITECTURE.md."""
    rules = _documented_import_rules()
    assert {"jit.py", "envs/", "agents/kernels/", "agents/loops/", "agents/api/", "agents/__init__.py"} <= set(rules)
    layered = [m for m in _package_modules() if _layer_of(m, rules) is not None]
    assert len(layered) >= len(_package_modules()) - len([m for m in _package_modules()
                                                          if m.startswith("kac_gym.benchmarks")]) - 1
    broken = []
    for module, path in _package_modules().items():
        layer = _layer_of(module, rules)
        if layer is None or layer == "benchmarks/":
            continue
        for imported in _package_imports(path):
            allowed = rules[layer]
            if imported != "kac_gym" and not any(imported == a or imported.startswith(a + ".")
                                                 for a in allowed):
                broken.append(f"{module} ({layer}) imports {imported}")
            if imported.startswith("kac_gym.benchmarks"):
                broken.append(f"{module} imports the benchmarks")
    assert broken == []


def test_every_compiled_function_goes_through_jit_kernel():
    """No bare numba.njit in agents/ or envs/; every compiled function there has kernel()'s options."""
    import importlib

    import numba

    bare = []
    for folder in ("agents", "envs"):
        for path in (PACKAGE / folder).rglob("*.py"):
            text = path.read_text(encoding="utf-8")
            if re.search(r"\bnjit\b|numba\.jit\b|@jit\b|from numba import", text):
                bare.append(str(path.relative_to(ROOT)))
    assert bare == []
    checked = 0
    for module, _ in _package_modules().items():
        if not module.startswith(("kac_gym.agents", "kac_gym.envs")):
            continue
        for name, obj in vars(importlib.import_module(module)).items():
            if isinstance(obj, numba.core.registry.CPUDispatcher):
                options = obj.targetoptions
                assert options["_nrt"] is False and options["error_model"] == "numpy", f"{module}.{name}"
                assert type(obj._cache).__name__ != "NullCache", f"{module}.{name} is not cached"
                checked += 1
    assert checked > 30
