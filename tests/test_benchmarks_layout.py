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
CARTPOLE_ROUTE = ["cli", "checks", "protocols.cartpole", "execution", "store", "statistics", "plots",
                  "csv_columns", "interrupts"]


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


def test_cartpole_command_loads_only_its_route(tmp_path):
    """``kac-bench cartpole`` (plots included) imports exactly the 9 route modules of kac_gym.benchmarks."""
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
