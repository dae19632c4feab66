"""``kac-bench aggregate``: normalisation, IQM, the stratified bootstrap, later-folder-wins,
--at-steps, and every usage error, on tiny gym folders written here."""

import json

import numpy as np
import pandas as pd
import pytest

from bench_helpers import run_cli, usage_error
from kac_gym.benchmarks import aggregate as agg

RUNS_HEADER = ("algo,run,seed,success,trials,env_steps,final_return,best_return,steps_to_target,"
               "train_wall_to_target_s,train_wall_s,wall_s,steps_per_s")


def write_gym_folder(path, env, budget, scores, eval_every=None, curves=None, train_s=None):
    """A gym folder: ``scores`` {algo: [final_return per run]}; ``curves`` {algo: [[return per eval]]};
    ``train_s`` {algo: training seconds of every run} (default 1.0; evaluation k at k * 0.1 s).

    Without a curve, each run's evaluations all return its final score.
    """
    eval_every = eval_every or budget
    path.mkdir(parents=True, exist_ok=True)
    protocol = {"command": "gym", "env": env, "runs": max(map(len, scores.values())),
                "budget": budget, "eval_every": eval_every, "eval_episodes": 1,
                "algos": list(scores)}
    (path / "config.json").write_text(json.dumps(
        {"format": 1, "commands": {"gym": {"protocol": protocol}}}))
    runs, trials = [RUNS_HEADER], ["algo,run,eval,env_steps,return_mean,return_std,train_wall_s"]
    for algo, values in scores.items():
        for run, final in enumerate(values):
            seconds = (train_s or {}).get(algo, 1.0)
            runs.append(f"{algo},{run},{run},False,1,{budget},{final},{final},,,{seconds},1.0,1.0")
            n_evals = budget // eval_every
            curve = (curves or {}).get(algo, [[final] * n_evals] * len(values))[run]
            for k, value in enumerate(curve, start=1):
                trials.append(f"{algo},{run},{k},{k * eval_every},{value},0.0,{k * 0.1}")
    (path / "gym_runs.csv").write_text("\n".join(runs) + "\n")
    (path / "gym_trials.csv").write_text("\n".join(trials) + "\n")
    return path


def hand_iqm(values):
    """The mean of the middle half of the sorted values (len divisible by 4)."""
    x = np.sort(values)
    q = len(x) // 4
    return x[q:len(x) - q].mean()


@pytest.fixture
def suite(tmp_path):
    """Two tasks; on B, ``ac`` has identical scores."""
    a = write_gym_folder(tmp_path / "a", "TaskA-v0", 100, {
        "random": [0, 0, 0, 0], "kac": [10, 20, 30, 100], "ac": [40, 50, 60, 70]})
    b = write_gym_folder(tmp_path / "b", "TaskB-v0", 100, {
        "random": [10, 10, 10, 10], "kac": [20, 30, 40, 50], "ac": [60, 60, 60, 60]})
    return a, b


def test_normalisation_and_iqm_by_hand(suite):
    result = agg.aggregate(suite, resamples=200)
    tasks = result.tasks.set_index(["env", "algo"])
    # TaskA: random 0, best = max(mean kac 40, mean ac 55) = 55
    assert tasks.loc[("TaskA-v0", "ac"), "norm_mean"] == pytest.approx(1.0)
    assert tasks.loc[("TaskA-v0", "kac"), "norm_mean"] == pytest.approx(40 / 55)
    assert tasks.loc[("TaskA-v0", "random"), "norm_mean"] == pytest.approx(0.0)
    # TaskB: random 10, best = ac's 60: kac (20..50 - 10) / 50
    kac_b = (np.array([20, 30, 40, 50]) - 10) / 50
    assert tasks.loc[("TaskB-v0", "kac"), "norm_iqm"] == pytest.approx(hand_iqm(kac_b))
    kac_a = np.array([10, 20, 30, 100]) / 55
    scores = result.scores.set_index("algo")
    assert scores.loc["kac", "iqm"] == pytest.approx(hand_iqm(np.concatenate([kac_a, kac_b])))
    assert scores.loc["kac", "mean"] == pytest.approx(np.concatenate([kac_a, kac_b]).mean())
    assert scores.loc["kac", "runs"] == 8 and scores.loc["kac", "tasks"] == 2
    low, high = scores.loc["kac", ["iqm_ci_low", "iqm_ci_high"]]
    assert low <= scores.loc["kac", "iqm"] <= high


def test_bootstrap_resamples_within_strata():
    # a stratum of identical values adds no variance: the CI of its statistic is a point
    constant, varied = np.full(6, 0.5), np.array([0.0, 1.0, 2.0, 3.0])
    first = agg.stratified_bootstrap([constant, varied], lambda s: s[0].mean(axis=1), 300, 0)
    assert np.all(first == 0.5)
    # each stratum keeps its size and draws only its own values
    seen = agg.stratified_bootstrap([constant, varied], lambda s: [x.shape for x in s], 300, 0)
    assert [tuple(s) for s in seen] == [(300, 6), (300, 4)]
    picked = agg.stratified_bootstrap([constant, varied], lambda s: s[1], 300, 0)
    assert set(np.unique(picked)) <= set(varied)
    # the pooled mean's spread comes from the varied stratum only: its count of 1.0 .. is binomial
    means = agg.stratified_bootstrap([constant, varied], lambda s: np.concatenate(s, 1).mean(1),
                                     2000, 0)
    assert np.std(means) == pytest.approx(np.std(varied) / np.sqrt(4) * 4 / 10, rel=0.1)


def test_ci_is_deterministic_for_a_seed_and_changes_with_it(suite):
    one = agg.aggregate(suite, seed=0, resamples=300).scores
    again = agg.aggregate(suite, seed=0, resamples=300).scores
    other = agg.aggregate(suite, seed=1, resamples=300).scores
    pd.testing.assert_frame_equal(one, again)
    def kac_ci(scores):
        return tuple(scores.set_index("algo").loc["kac", ["iqm_ci_low", "iqm_ci_high"]])

    assert kac_ci(one) != kac_ci(other)


def test_a_task_of_identical_scores_gives_a_point_ci(tmp_path):
    folder = write_gym_folder(tmp_path / "c", "TaskC-v0", 100, {
        "random": [0, 0, 0], "ac": [5, 5, 5], "kac": [1, 2, 3]})
    scores = agg.aggregate([folder], resamples=200).scores.set_index("algo")
    assert scores.loc["ac", ["iqm", "iqm_ci_low", "iqm_ci_high"]].tolist() == [1.0, 1.0, 1.0]


def test_profile_averages_tasks_equally(suite):
    profile = agg.aggregate(suite, resamples=100).profile
    ac = profile[profile["algo"] == "ac"].set_index("tau")
    # ac's norm on A: 40..70 / 55 = 0.73, 0.91, 1.09, 1.27; on B: all 1.0 (not > 1.0)
    assert ac.loc[0.9, "fraction"] == pytest.approx((3 / 4 + 1) / 2)
    assert ac.loc[1.0, "fraction"] == pytest.approx((2 / 4 + 0) / 2)
    assert ac.loc[0.0, "fraction"] == 1.0 and ac.loc[1.2, "fraction"] == pytest.approx(1 / 8)
    assert (profile["ci_low"] <= profile["fraction"] + 1e-12).all()


def test_later_folder_wins(tmp_path, suite):
    tuned = write_gym_folder(tmp_path / "tuned", "TaskA-v0", 100, {"kac": [55, 55, 55, 55]})
    result = agg.aggregate([*suite, tuned], resamples=100)
    tasks = result.tasks.set_index(["env", "algo"])
    assert tasks.loc[("TaskA-v0", "kac"), "folder"] == str(tuned)
    assert tasks.loc[("TaskA-v0", "kac"), "score_mean"] == 55
    assert tasks.loc[("TaskA-v0", "ac"), "folder"] == str(suite[0])
    assert any("replace" in note and "TaskA-v0 kac" in note for note in result.notes)
    # listed first, the tuned folder loses to the suite's kac
    first = agg.aggregate([tuned, *suite], resamples=100).tasks.set_index(["env", "algo"])
    assert first.loc[("TaskA-v0", "kac"), "score_mean"] == 40


def test_at_steps_picks_the_evaluation_and_leaves_out_short_budgets(tmp_path):
    long = write_gym_folder(tmp_path / "long", "TaskA-v0", 400, {
        "random": [0, 0], "kac": [0, 0], "ppo": [0, 0]}, eval_every=100,
        curves={"kac": [[1, 2, 3, 4], [5, 6, 7, 8]], "ppo": [[10, 20, 30, 40], [10, 20, 30, 40]]})
    short = write_gym_folder(tmp_path / "short", "TaskA-v0", 100, {"sac": [9, 9]})
    result = agg.aggregate([long, short], at_steps=250, resamples=100)
    tasks = result.tasks.set_index("algo")
    # the last evaluation at or before 250 is the one at 200: kac 2 and 6, ppo 20
    assert tasks.loc["kac", "score_mean"] == pytest.approx(4.0)
    assert tasks.loc["ppo", "score_mean"] == pytest.approx(20.0)
    assert tasks.loc["sac", "runs"] == 0 and "--at-steps 250" in tasks.loc["sac", "note"]
    assert "sac" not in set(result.scores["algo"])
    assert any("sac" in note and "left out" in note for note in result.notes)
    criteria = result.criteria.iloc[0]
    assert criteria["ours_ge_ppo"] == False and criteria["equal_steps"] == True  # noqa: E712
    # random's bound is its final score; best is ppo's mean at step 200
    assert tasks.loc["ppo", "norm_mean"] == pytest.approx(1.0)


def test_criteria(tmp_path):
    folder = write_gym_folder(tmp_path / "c", "TaskA-v0", 100, {
        "random": [0], "kac": [95], "ac": [100], "fast-ahc": [50], "ppo": [90]})
    row = agg.aggregate([folder], resamples=50).criteria.iloc[0]
    assert row["best_ours"] == "ac" and row["kac_within_10pct"] == True  # noqa: E712
    assert row["ours_ge_ppo"] == True and row["equal_steps"] == True  # noqa: E712


def test_command_writes_every_file(tmp_path, suite, capsys):
    out = tmp_path / "out"
    assert run_cli("aggregate", *suite, "--out", out, "--resamples", 100, "--no-plots") == 0
    printed = capsys.readouterr().out
    assert "kac" in printed and "95% CI" in printed
    for name in ("aggregate_scores.csv", "aggregate_tasks.csv", "aggregate_criteria.csv",
                 "aggregate_profile.csv", "config.json"):
        assert (out / name).exists(), name
    entry = json.loads((out / "config.json").read_text())["commands"]["aggregate"]
    assert entry["protocol"]["resamples"] == 100 and entry["protocol"]["seed"] == 0
    assert entry["protocol"]["folders"] == [str(p) for p in suite]
    assert "numpy" in entry["versions"]
    scores = pd.read_csv(out / "aggregate_scores.csv")
    assert list(scores.columns) == ["algo", "iqm", "iqm_ci_low", "iqm_ci_high", "mean", "runs",
                                    "tasks"]


def test_command_writes_the_plots(tmp_path, suite):
    pytest.importorskip("matplotlib")
    out = tmp_path / "out"
    assert run_cli("aggregate", *suite, "--out", out, "--resamples", 50, "--quiet") == 0
    for name in ("aggregate_iqm", "aggregate_profile"):
        assert (out / f"{name}.png").stat().st_size > 0 and (out / f"{name}.svg").exists()


# ----------------------------------------------------------------------------- usage errors

def _one_line_error(err: str, text: str) -> None:
    line = err.strip().splitlines()[-1]
    assert line.startswith("kac-bench aggregate: error: "), err
    assert text in line, err


def test_no_folder(tmp_path, capsys):
    _one_line_error(usage_error(capsys, "aggregate", "--out", tmp_path / "o"),
                    "at least one gym folder")


def test_folder_without_gym_runs(tmp_path, capsys):
    folder = write_gym_folder(tmp_path / "a", "TaskA-v0", 100, {"random": [0], "kac": [1]})
    (folder / "gym_runs.csv").unlink()
    (folder / "gym_trials.csv").unlink()
    _one_line_error(usage_error(capsys, "aggregate", folder, "--out", tmp_path / "o"),
                    "has no gym_runs.csv")


def test_missing_folder(tmp_path, capsys):
    _one_line_error(usage_error(capsys, "aggregate", tmp_path / "nope", "--out", tmp_path / "o"),
                    "is not a folder")


def test_non_gym_folder(tmp_path, capsys):
    folder = tmp_path / "cartpole"
    folder.mkdir()
    (folder / "config.json").write_text(json.dumps(
        {"format": 1, "commands": {"cartpole": {"protocol": {"runs": 1}}}}))
    (folder / "cartpole_runs.csv").write_text("algo,run\nkac,0\n")
    _one_line_error(usage_error(capsys, "aggregate", folder, "--out", tmp_path / "o"),
                    "is not a kac-bench gym folder (its config.json holds cartpole")


def test_no_random_rows(tmp_path, capsys):
    folder = write_gym_folder(tmp_path / "a", "TaskA-v0", 100, {"kac": [1, 2]})
    _one_line_error(usage_error(capsys, "aggregate", folder, "--out", tmp_path / "o"),
                    "task TaskA-v0 has no 'random' runs")
    assert not (tmp_path / "o").exists()  # nothing written before the inputs are checked


@pytest.mark.parametrize("value,text", [("0", "--at-steps must be >= 1"),
                                        ("50", "no evaluation at or before env step 50"),
                                        ("1000", "no algorithm on TaskA-v0 has a budget of 1000")])
def test_bad_at_steps(tmp_path, capsys, value, text):
    folder = write_gym_folder(tmp_path / "a", "TaskA-v0", 400, {"random": [0], "kac": [1]},
                              eval_every=100)
    _one_line_error(usage_error(capsys, "aggregate", folder, "--out", tmp_path / "o",
                                "--at-steps", value), text)


def test_bad_resamples_and_out(tmp_path, capsys, suite):
    _one_line_error(usage_error(capsys, "aggregate", *suite, "--out", tmp_path / "o",
                                "--resamples", "0"), "--resamples must be >= 1")
    _one_line_error(usage_error(capsys, "aggregate", *suite, "--out", suite[0]),
                    "is one of the input folders")


def test_time_ratios_of_the_sb3_algorithms_to_the_best_of_ours(tmp_path):
    folder = write_gym_folder(tmp_path / "t", "TaskT-v0", 100, {
        "random": [0, 0], "ac": [50, 50], "kac": [10, 10], "ppo": [60, 60], "sac": [70, 70]},
        train_s={"ac": 2.0, "kac": 1.0, "ppo": 30.0, "sac": 100.0})
    row = agg.aggregate([folder], resamples=50).criteria.iloc[0]
    assert row["best_ours"] == "ac"
    assert row["ppo_time_ratio"] == pytest.approx(15.0) and row["sac_time_ratio"] == pytest.approx(50.0)
    tasks = agg.aggregate([folder], resamples=50).tasks.set_index("algo")
    assert tasks.loc["sac", "train_s_mean"] == pytest.approx(100.0)
    # at --at-steps: the seconds of the evaluation used (evaluation k at k * 0.1 s in these folders)
    at = agg.aggregate([folder], at_steps=100, resamples=50).tasks.set_index("algo")
    assert at.loc["ppo", "train_s_mean"] == pytest.approx(0.1)


def test_reach_times_of_the_best_of_ours_to_each_sb3_score(tmp_path):
    """ac's evaluations (0.1 s apart): [10, 40, 60] and [10, 20, 30]; ppo's mean final 50, 60 s a run."""
    folder = write_gym_folder(tmp_path / "r", "TaskR-v0", 300, {
        "random": [0, 0], "ac": [60, 30], "ppo": [50, 50]}, eval_every=100,
        curves={"ac": [[10, 40, 60], [10, 20, 30]]}, train_s={"ppo": 60.0})
    row = agg.aggregate([folder], resamples=50).criteria.iloc[0]
    assert row["best_ours"] == "ac" and row["ppo_reached"] == "1/2"
    assert row["ppo_reach_s"] == pytest.approx(0.3)       # run 0 first reaches 50 at its third evaluation
    assert row["ppo_reach_ratio"] == pytest.approx(60.0 / 0.3)
