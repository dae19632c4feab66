"""kac-bench sweep with tiny grids and budgets: schema, resume, determinism, bad files."""

import json

import pytest

from bench_helpers import TINY_CARTPOLE, read, run_cli, without_wall, usage_error

TINY = """
protocol = "cartpole"
algos = ["kac", "ac"]
runs = 3
max_trials = 30
success_steps = 200
"""
GRID = TINY + """
[grid]
agent.hashing = ["paper", "hash"]
kac.beta = [0.04, 25.0]
"""
CARTPOLE_STATS = ["runs", "successes", "success_rate", "success_ci_low", "success_ci_high",
                  "min_trials", "max_trials", "mean_trials", "median_trials", "mean_ci_low",
                  "mean_ci_high", "env_steps", "wall_s"]


def _file(tmp_path, text, name="sweep.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _sweep(config, out, *extra):
    return run_cli("sweep", config, "--out", out, "--quiet", "--no-plots", *extra)


def test_summary_schema_and_shared_cells(tmp_path):
    config = _file(tmp_path, GRID)
    assert _sweep(config, tmp_path / "out", "--workers", 1) == 0
    out = tmp_path / "out"
    summary = read(out, "sweep_summary.csv")
    assert list(summary.columns) == ["point", "name", "agent.hashing", "kac.beta", "algo",
                                     "cell", *CARTPOLE_STATS]
    assert len(summary) == 4 * 2 and list(summary["runs"]) == [3] * 8
    assert list(summary["algo"]) == ["kac", "ac"] * 4
    # AC does not take beta: the two beta points share its cell (run once)
    ac = summary[summary["algo"] == "ac"]
    assert ac["cell"].nunique() == 2
    assert len(list((out / "cells").iterdir())) == 6
    cell = out / "cells" / summary["cell"][0]
    assert list(read(cell, "cartpole_runs.csv")["run"]) == [0, 1, 2]
    assert json.loads((cell / "cell.json").read_text())["agent_kwargs"] == {
        "hashing": "paper", "beta": 0.04}
    points = read(out, "sweep_points.csv")
    assert list(points.columns) == ["point", "name", "agent.hashing", "kac.beta",
                                    "cell_kac", "cell_ac"]
    entry = json.loads((out / "config.json").read_text())["commands"]["sweep"]
    assert entry["protocol"]["runs"] == 3 and len(entry["protocol"]["points"]) == 4
    assert "commit" in entry["git"]


def test_a_point_equals_the_table_command(tmp_path):
    """The sweep's runs of a setting are those of ``kac-bench cartpole`` with it."""
    config = _file(tmp_path, TINY + '[[point]]\nname = "hash"\nagent.hashing = "paper"\n')
    _sweep(config, tmp_path / "sweep", "--workers", 1)
    run_cli(*TINY_CARTPOLE, "--algos", "kac,ac", "--agent-arg", 'hashing="paper"',
            "--workers", 1, "--out", tmp_path / "table")
    table = without_wall(read(tmp_path / "table", "cartpole_runs.csv"))
    summary = read(tmp_path / "sweep", "sweep_summary.csv")
    for algo in ("kac", "ac"):
        cell = tmp_path / "sweep" / "cells" / summary.loc[summary["algo"] == algo, "cell"].item()
        mine = without_wall(read(cell, "cartpole_runs.csv"))
        assert mine.equals(table[table["algo"] == algo].reset_index(drop=True)), algo


def test_workers_1_and_2_give_the_same_results(tmp_path):
    config = _file(tmp_path, GRID)
    _sweep(config, tmp_path / "w1", "--workers", 1)
    _sweep(config, tmp_path / "w2", "--workers", 2)
    a, b = read(tmp_path / "w1", "sweep_summary.csv"), read(tmp_path / "w2", "sweep_summary.csv")
    assert without_wall(a).equals(without_wall(b))
    for cell in a["cell"]:
        for name in ("cartpole_runs.csv", "cartpole_trials.csv"):
            x = read(tmp_path / "w1" / "cells" / cell, name)
            y = read(tmp_path / "w2" / "cells" / cell, name)
            assert without_wall(x).equals(without_wall(y)), (cell, name)


def test_resume_and_extension(tmp_path, capsys):
    out = tmp_path / "out"
    _sweep(_file(tmp_path, GRID.replace("runs = 3", "runs = 2")), out, "--workers", 1)
    capsys.readouterr()
    # the same file again: nothing runs
    _sweep(_file(tmp_path, GRID.replace("runs = 3", "runs = 2")), out, "--workers", 1)
    assert "nothing to run" in capsys.readouterr().err
    # more runs and one more point: only the new runs run; equal to a fresh sweep
    bigger = GRID.replace('kac.beta = [0.04, 25.0]', 'kac.beta = [0.04, 25.0, 100.0]')
    _sweep(_file(tmp_path, bigger), out, "--workers", 1)
    assert "running 12 runs" in capsys.readouterr().err   # 8 cells x 3 runs - 6 x 2 done
    _sweep(_file(tmp_path, bigger, "fresh.toml"), tmp_path / "fresh", "--workers", 2)
    assert without_wall(read(out, "sweep_summary.csv")).equals(
        without_wall(read(tmp_path / "fresh", "sweep_summary.csv")))
    # another budget is refused
    err = usage_error(capsys, "sweep", _file(tmp_path, bigger.replace("max_trials = 30",
                                                                   "max_trials = 31")),
                 "--out", out, "--quiet")
    assert "different configuration" in err and "max_trials" in err


def test_start_state_bounds(tmp_path):
    text = TINY.replace('["kac", "ac"]', '["kac"]') + """
[[point]]
name = "default"
[[point]]
name = "fixed start"
reset.low = 0.01
reset.high = 0.01
"""
    _sweep(_file(tmp_path, text), tmp_path / "out", "--workers", 1)
    summary = read(tmp_path / "out", "sweep_summary.csv")
    fixed = tmp_path / "out" / "cells" / summary["cell"][1]
    traj = read(fixed, "cartpole_trajectory_kac.csv")
    assert traj.loc[0, ["x", "x_dot", "theta", "theta_dot"]].tolist() == pytest.approx(
        [0.01] * 4, abs=1e-7)
    assert summary["cell"][0] != summary["cell"][1]


def test_acrobot_sweep_schema(tmp_path):
    text = """
protocol = "acrobot"
algos = ["kac"]
runs = 2
trials = 10
max_steps = 50
[grid]
env.goal = ["theta1", "tip"]
"""
    assert _sweep(_file(tmp_path, text), tmp_path / "out", "--workers", 1) == 0
    summary = read(tmp_path / "out", "sweep_summary.csv")
    assert list(summary.columns) == [
        "point", "name", "env.goal", "algo", "cell", "seeds", "trials", "successes",
        "success_rate", "success_ci_low", "success_ci_high", "final_success_rate",
        "min_steps", "max_steps", "mean_steps", "median_steps", "mean_ci_low",
        "mean_ci_high", "env_steps", "wall_s"]
    assert list(summary["trials"]) == [20, 20]


def test_plots_png_and_svg(tmp_path):
    pytest.importorskip("matplotlib")
    run_cli("sweep", _file(tmp_path, GRID), "--out", tmp_path / "out", "--quiet",
            "--workers", 1)
    for name in ("sweep_success_rate", "sweep_mean_trials", "sweep_heatmap_success_rate"):
        for fmt in ("png", "svg"):
            assert (tmp_path / "out" / f"{name}.{fmt}").stat().st_size > 0


@pytest.mark.parametrize("text, message", [
    (TINY + "rnus = 3\n[grid]\nagent.alpha = [0.1]\n", "unknown key(s) rnus"),
    (TINY + "[grid]\nagent.alpah = [0.1]\n", "unknown agent argument 'agent.alpah'"),
    (TINY + "[grid]\nagent.beta = [0.1]\n", "kac.beta"),
    (TINY + "[grid]\nenv.gravity = [9.8]\n", "unknown env argument 'env.gravity'"),
    (TINY + "[grid]\nfoo.bar = [1]\n", "unknown setting namespace 'foo'"),
    (TINY + "[grid]\nfast-ahc.lam = [0.1]\n", "not in algos"),
    (TINY, "empty grid"),
    (TINY + "[grid]\nagent.alpha = []\n", "non-empty list"),
    (TINY.replace('"cartpole"', '"mountaincar"') + "[grid]\nagent.alpha = [0.1]\n",
     "unknown protocol 'mountaincar'"),
    (TINY + "trials = 5\n[grid]\nagent.alpha = [0.1]\n", "unknown key(s) trials"),
    (TINY + "[grid]\nagent.gamma = [0.9, 2.0]\n", "gamma must be in"),
    (TINY + "[grid]\nagent.hashing = [\"paper\", \"modulo\"]\n", "hashing must be one of"),
    (TINY + "[grid]\nenv.friction = [\"sticky\"]\n", "friction must be one of"),
    (TINY + "[grid]\nreset.low = [0.1]\nreset.high = [0.0]\n", "reset.low must be <="),
    (TINY + "[grid]\nreset.low = [[0.1, 0.1, 0.1, 0.1]]\nreset.high = [0.2]\n", "finite number"),
    (TINY + "[grid]\nreset.low = [0.1]\n", "both reset.low and reset.high"),
    (TINY.replace('["kac", "ac"]', '["fast-ahc"]') + '[grid]\nagent.hashing = ["none"]\n',
     "full covariance over 16384"),
    (TINY + "[grid\n", "not valid TOML"),
])
def test_bad_files_fail_before_any_run(tmp_path, capsys, text, message):
    err = usage_error(capsys, "sweep", _file(tmp_path, text), "--out", tmp_path / "out", "--quiet")
    assert message in err, err
    assert not (tmp_path / "out" / "cells").exists()


def test_missing_file(tmp_path, capsys):
    err = usage_error(capsys, "sweep", tmp_path / "nope.toml", "--out", tmp_path / "out")
    assert "cannot read sweep file" in err


CONTROLS_ACROBOT = """
protocol = "acrobot"
algos = ["kac", "frozen", "random"]
runs = 2
trials = 5
max_steps = 60

[grid]
env.integrator = ["euler4", "semi_euler4"]
env.max_torque = [1.0, 5.0]
"""


def test_controls_in_a_sweep_and_the_panel_plots(tmp_path):
    config = _file(tmp_path, CONTROLS_ACROBOT)
    out = tmp_path / "out"
    assert run_cli("sweep", config, "--out", out, "--quiet", "--workers", 1) == 0
    summary = read(out, "sweep_summary.csv")
    assert len(summary) == 4 * 3 and set(summary["algo"]) == {"kac", "frozen", "random"}
    assert list(summary["seeds"]) == [2] * 12
    for name in ("sweep_success_rate_vs_max_torque", "sweep_mean_steps_vs_max_torque"):
        assert (out / f"{name}.png").stat().st_size > 0


def test_the_random_control_ignores_agent_settings_but_not_an_unknown_one(tmp_path, capsys):
    from kac_gym.benchmarks.sweep.config import load_sweep

    config = _file(tmp_path, CONTROLS_ACROBOT + 'agent.sigma_reading = ["std", "variance"]\n')
    sweep = load_sweep(str(config))
    random_cells = {sweep.cell(p, "random").key for p in sweep.points}
    assert len(sweep.points) == 8 and len(random_cells) == 4  # one per physics, not per sigma
    assert sweep.cell(sweep.points[0], "random").agent_kwargs == {}
    only_random = _file(tmp_path, CONTROLS_ACROBOT.replace('algos = ["kac", "frozen", "random"]',
                                                           'algos = ["random"]')
                        + 'agent.sigma_reading = ["std"]\n', "r.toml")
    err = usage_error(capsys, "sweep", only_random, "--out", tmp_path / "out")
    assert "random" in err and "sigma_reading" in err


def test_a_sweep_with_a_description_resumes(tmp_path):
    config = _file(tmp_path, 'description = "a described sweep"\n' + GRID)
    out = tmp_path / "out"
    assert _sweep(config, out, "--workers", 1) == 0
    first = read(out, "sweep_summary.csv")
    assert _sweep(config, out, "--workers", 1) == 0  # resumes: nothing left to run
    assert read(out, "sweep_summary.csv").equals(first)
    assert json.loads((out / "config.json").read_text())["commands"]["sweep"]["protocol"][
        "description"] == "a described sweep"
