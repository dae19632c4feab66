"""kac-bench tune's study.db: hostile files are one-line errors, never a silent restart (issue 30, cases 2, 12)."""

import os
import sqlite3
import subprocess
import sys

import pytest

from bench_helpers import run_cli, usage_error

optuna = pytest.importorskip("optuna")

from kac_gym.benchmarks.tune.storage import StudyFileRefused, check_study_file  # noqa: E402

TINY = ["tune", "--env", "Pendulum-v1", "--algo", "kac", "--budget", 400, "--eval-every", 200,
        "--eval-episodes", 1, "--selection-seeds", 2, "--startup-trials", 2, "--quiet"]


@pytest.fixture
def study_db(tmp_path):
    """A folder with a 2-trial study 'tune' (float and categorical parameters)."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    path = tmp_path / "study.db"
    study = optuna.create_study(storage=f"sqlite:///{path}", study_name="tune", direction="maximize")

    def objective(trial):
        x = trial.suggest_float("x", 0.0, 1.0)
        trial.report(x, 1)
        return x + trial.suggest_categorical("c", [1, 2, 3])

    study.optimize(objective, n_trials=2)
    return path


def _refused(path, match, recorded=2):
    with pytest.raises(StudyFileRefused, match=match):
        check_study_file(path, "tune", recorded)


def _sql(path, statement):
    con = sqlite3.connect(path)
    con.execute(statement)
    con.commit()
    con.close()


def test_the_folders_own_study_passes(study_db):
    check_study_file(study_db, "tune", 2)
    check_study_file(study_db.parent / "missing.db", "tune", 0)   # a new study


def test_emptied_or_missing_study_with_recorded_trials_is_refused(study_db):
    study_db.write_bytes(b"")
    _refused(study_db, "trials are lost")
    study_db.unlink()
    _refused(study_db, "trials are lost")
    check_study_file(study_db, "tune", 0)


def test_other_schema_and_other_study_are_refused(study_db, tmp_path):
    _sql(study_db, "UPDATE studies SET study_name = 'other'")
    _refused(study_db, "holds the study \\['other'\\]")
    other = tmp_path / "other.db"
    _sql(other, "CREATE TABLE foo (x)")
    _refused(other, "not an Optuna study")


@pytest.mark.parametrize("corrupt", ["random", "truncated", "flipped"])
def test_corrupt_files_are_refused(study_db, corrupt):
    raw = study_db.read_bytes()
    if corrupt == "random":
        study_db.write_bytes(os.urandom(len(raw)))
    elif corrupt == "truncated":
        study_db.write_bytes(raw[: len(raw) // 2])
    else:
        flipped = bytearray(raw)
        for i in range(200, len(flipped), 997):
            flipped[i] ^= 0xFF
        study_db.write_bytes(bytes(flipped))
    _refused(study_db, "not an SQLite database|corrupt|can not be read|not an Optuna")


def test_directory_symlink_and_hard_link_are_refused(study_db, tmp_path):
    folder = tmp_path / "dir.db"
    folder.mkdir()
    _refused(folder, "not a regular file")
    link = tmp_path / "zero.db"
    link.symlink_to("/dev/zero")
    _refused(link, "symbolic link")
    shared = tmp_path / "shared.db"
    shared.symlink_to(study_db)
    _refused(shared, "symbolic link")
    hard = tmp_path / "hard.db"
    os.link(study_db, hard)
    _refused(hard, "2 hard links")


def test_a_locked_database_is_refused_at_once(study_db):
    holder = sqlite3.connect(study_db, isolation_level=None)
    holder.execute("BEGIN IMMEDIATE")
    try:
        _refused(study_db, "locked by another program")
    finally:
        holder.execute("ROLLBACK")
        holder.close()


@pytest.mark.parametrize("statement, match", [
    ("UPDATE trial_values SET value = NULL", "value NULL"),
    ("UPDATE trial_values SET value = 1e300", "value 1e\\+300"),
    ("UPDATE trial_intermediate_values SET intermediate_value = NULL", "intermediate value NULL"),
    ("UPDATE trial_params SET param_value = 1e300 WHERE param_name = 'x'", "outside \\[0.0, 1.0\\]"),
    ("UPDATE trial_params SET param_value = 1e300 WHERE param_name = 'c'", "not an index"),
])
def test_values_this_command_never_writes_are_refused(study_db, statement, match):
    _sql(study_db, statement)
    _refused(study_db, match)


def test_cli_refuses_an_emptied_study_and_a_shared_one(tmp_path, capsys):
    out = tmp_path / "a"
    run_cli(*TINY, "--trials", 2, "--out", out)
    before = (out / "tune_trials.csv").read_text()
    (out / "study.db").write_bytes(b"")
    err = usage_error(capsys, *TINY, "--trials", 3, "--out", out)
    assert "trials are lost" in err
    assert (out / "tune_trials.csv").read_text() == before
    other = tmp_path / "b"
    other.mkdir()
    (other / "study.db").symlink_to(tmp_path / "c.db")
    assert "symbolic link" in usage_error(capsys, *TINY, "--trials", 2, "--out", other)
    assert not (other / "config.json").exists()   # refused before anything is written


def test_failed_attribute_matches_the_command():
    from kac_gym.benchmarks.tune import run, storage

    assert storage.FAILED_ATTR == run.FAILED_ATTR


def test_recorded_trials_counts_rows_not_lines(tmp_path):
    from kac_gym.benchmarks.tune.storage import recorded_trials

    (tmp_path / "tune_trials.csv").write_text('trial,state,failed\n0,fail,"two\nlines"\n1,complete,\n')
    assert recorded_trials(tmp_path) == 2
    assert recorded_trials(tmp_path / "none") == 0
