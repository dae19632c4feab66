"""The user documents: a short README with the two commands, docs/ that hold the rest."""

import re
import tomllib
from pathlib import Path

import kac_gym.envs.acrobot_dynamics as acrobot_dynamics
import kac_gym.envs.cartpole_dynamics as cartpole_dynamics

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
USER_DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_readme_is_short_and_starts_with_install_train_evaluate_save():
    lines = README.splitlines()
    assert len(lines) <= 250
    first_screen = "\n".join(lines[:60])
    for word in ("## Install", "pip install", ".learn(", "evaluate_policy", ".save(", ".load("):
        assert word in first_screen, word


def test_readme_test_command_is_the_ci_command():
    ci = (ROOT / ".ci" / "run").read_text().strip().splitlines()[-1]
    assert ci.startswith("python3 -m pip install torch==")
    assert f"```bash\n{ci}\n```" in README
    assert "kac-bench cartpole --runs 100 --out results/cartpole" in README


def test_no_work_history_in_user_documents():
    pattern = re.compile(r"\bsession \d|\bsitting\b|\d\d:\d\d UTC|load average|\bwt-[a-z]|"
                         r"\bissue \d+|\b20\d\d-\d\d-\d\d\b", re.IGNORECASE)
    for path in USER_DOCS:
        hits = [m.group(0) for m in pattern.finditer(path.read_text())]
        assert not hits, f"{path.name}: {hits}"


def test_relative_links_resolve():
    for path in USER_DOCS:
        for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", path.read_text()):
            assert (path.parent / target).exists(), f"{path.name}: {target}"


def test_docstrings_cite_the_physics_file_in_the_repository():
    physics = (ROOT / "docs" / "physics.md").read_text()
    for module in (cartpole_dynamics, acrobot_dynamics):
        assert "docs/physics.md" in module.__doc__
    for path in (ROOT / "kac_gym").rglob("*.py"):
        assert "/work/shared" not in path.read_text(), path
    # the corrected equations are in the file they cite
    assert "ddt1 = -(d2 ddt2 + phi1) / d1" in physics and "ddt1   = -(d2 ddt2 + phi1) / d1" in \
        acrobot_dynamics.__doc__
    assert "(m1 lc1 + m2 l1)" in physics
    assert "mu_c sgn(x_dot)) / (m_c + m))" in physics


def test_doctests_of_the_moved_examples_run_in_ci():
    options = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert {"README.md", "docs"} <= set(options["testpaths"])
    assert "--doctest-glob=docs/*.md" in options["addopts"]
    assert ">>> " in (ROOT / "docs" / "usage.md").read_text()


def test_every_package_path_named_in_the_docs_exists():
    """docs/ named kac_gym/agents/generic_preset.py and observation_checks.py after they moved to
    agents/api/ (issue 29): every kac_gym/... .py / .toml path in README.md and docs/ exists."""
    pattern = re.compile(r"kac_gym/[\w/.]+?\.(?:py|toml)\b")
    missing = [f"{path.name}: {name}" for path in USER_DOCS for name in pattern.findall(path.read_text())
               if not (ROOT / name).exists()]
    assert missing == []


def test_every_doc_is_linked_from_the_readme_or_another_doc():
    """docs/robustness.md and docs/hyperparams.md were linked from nowhere (issue 29)."""
    links = {}
    for path in USER_DOCS:
        for target in re.findall(r"\]\(([^)#:]+\.md)(?:#[^)]*)?\)", path.read_text()):
            links.setdefault((path.parent / target).resolve(), set()).add(path.name)
    unlinked = [p.name for p in USER_DOCS[1:] if not links.get(p.resolve(), set()) - {p.name}]
    assert unlinked == []


def test_benchmarks_md_lists_every_command():
    """docs/benchmarks.md's command list left out `tune` (issue 29)."""
    import argparse

    from kac_gym.benchmarks.cli import build_parser

    block = (ROOT / "docs" / "benchmarks.md").read_text().split("```", 2)[1]
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert [c for c in sub.choices if f"kac-bench {c} " not in block and f"kac-bench {c}\n" not in block] == []
