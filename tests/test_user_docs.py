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
