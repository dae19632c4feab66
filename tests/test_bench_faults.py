"""kac-bench under faults (issue 10, items 2, 3, 5, 6, 7): no silent mix, no hang, usage errors."""

import fcntl
import io
import itertools
import os
import signal
import socket
import subprocess
import sys
import time

import pandas as pd
import pytest

from bench_helpers import TINY_CARTPOLE, read, run_cli, without_wall, usage_error
from kac_gym.benchmarks import execution


KAC_ONLY = [*TINY_CARTPOLE, "--algos", "kac", "--workers", 1]


# ----------------------------------------------------------------------------- item 2

def test_a_locked_out_folder_is_refused(tmp_path, capsys):
    """Another process holding the folder's lock: a usage error, nothing written."""
    with open(tmp_path / ".kac-bench.lock", "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        err = usage_error(capsys, *KAC_ONLY, "--out", tmp_path)
    assert "another kac-bench" in err
    assert not (tmp_path / "cartpole_runs.csv").exists()
    assert run_cli(*KAC_ONLY, "--out", tmp_path) == 0  # released: fine


def test_plot_refuses_a_folder_being_written(tmp_path, capsys):
    """kac-bench plot sorts the CSVs and rewrites summaries: not while a run holds the lock."""
    run_cli(*KAC_ONLY, "--out", tmp_path)
    before = (tmp_path / "cartpole_runs.csv").read_bytes()
    with open(tmp_path / ".kac-bench.lock", "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        err = usage_error(capsys, "plot", tmp_path)
    assert "another kac-bench" in err
    assert (tmp_path / "cartpole_runs.csv").read_bytes() == before
    assert run_cli("plot", tmp_path, "--quiet") == 0  # released: fine


def test_results_without_config_json_are_refused(tmp_path, capsys):
    run_cli(*KAC_ONLY, "--out", tmp_path)
    (tmp_path / "config.json").unlink()
    err = usage_error(capsys, *KAC_ONLY, "--runs", 4, "--out", tmp_path)
    assert "no config.json" in err


def test_resume_drops_and_reports_duplicate_and_foreign_rows(tmp_path, capsys):
    run_cli(*KAC_ONLY, "--out", tmp_path)
    runs_csv = tmp_path / "cartpole_runs.csv"
    clean = runs_csv.read_text()
    lines = clean.splitlines()
    header, rows = lines[0], lines[1:]
    foreign_run = rows[0].replace("kac,0,", "kac,7,", 1)             # a run index beyond --runs
    other_seed = rows[1].split(",")
    other_seed[2] = "12345"                                       # a run of another --seed
    runs_csv.write_text("\n".join([header, rows[0], rows[0], foreign_run, rows[2],
                                   ",".join(other_seed)]) + "\n")
    capsys.readouterr()
    run_cli(*KAC_ONLY, "--out", tmp_path)
    messages = capsys.readouterr().err  # kac-bench prints warnings as "kac-bench: warning: ..."
    assert "kac-bench: warning: " in messages
    assert "not part of this protocol" in messages and "duplicated" in messages
    again = without_wall(read(tmp_path, "cartpole_runs.csv"))  # run 1 ran again, the rest kept
    pd.testing.assert_frame_equal(again, without_wall(pd.read_csv(io.StringIO(clean))))
    assert read(tmp_path, "cartpole_summary.csv")["runs"].tolist() == [3]


def test_job_list_is_lazy():
    """An endless job stream: the first results arrive (the old code built the whole list)."""
    from kac_gym.benchmarks.execution import Job

    def task(job, params):
        return job.run

    jobs = (Job(algo="kac", run=i, seed=i) for i in itertools.count())
    assert list(itertools.islice(execution.iter_results(task, {}, jobs, workers=1), 3)) == [0, 1, 2]


def test_huge_runs_is_a_usage_error(tmp_path, capsys):
    assert "--runs must be <=" in usage_error(capsys, *KAC_ONLY, "--runs", 10**9, "--out", tmp_path)


# ----------------------------------------------------------------------------- item 3

#: a workload that can not finish before the signal (~2000 runs of up to 2000 trials, minutes of
#: work): a run that ended first would exit 0 (the flake of issue 22), whatever the signal does
SIGINT_ARGV = ["cartpole", "--runs", "2000", "--workers", "2", "--max-trials", "2000", "--algos", "kac",
               "--quiet", "--no-plots"]
#: seconds after config.json: warm-up (in the parent), forkserver start, worker start, runs
SIGINT_OFFSETS = [0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0]
#: how many of the fifty SIGINT commands run at once
CONCURRENT_SIGINTS = 4


def _interrupt(out, offset: float) -> tuple[int, str]:
    """Start kac-bench in its own process group, SIGINT the group (as Ctrl-C does) ``offset`` s
    after config.json appears; return (exit code, stderr). Fails if it is not done 15 s later."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-m", "kac_gym.benchmarks", *SIGINT_ARGV, "--out", str(out)],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        deadline = time.time() + 120
        while not (out / "config.json").exists() and proc.poll() is None and time.time() < deadline:
            time.sleep(0.01)  # config.json is written after the SIGINT handler is installed
        time.sleep(offset)
        assert proc.poll() is None, f"kac-bench ended before the signal: {proc.stderr.read()[-2000:]!r}"
        os.killpg(proc.pid, signal.SIGINT)
        try:
            _, err = proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            pytest.fail(f"kac-bench did not exit within 15 s of SIGINT (offset {offset} s)")
        return proc.returncode, err.decode()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def _check_interrupted(out, code: int, err: str) -> None:
    assert code == 130, (code, err[-3000:])
    assert "Traceback" not in err and "Error" not in err, err[-3000:]
    assert "interrupted; finished runs are saved" in err
    if (out / "cartpole_runs.csv").exists():  # not yet created at the earliest signals
        frame = pd.read_csv(out / "cartpole_runs.csv")  # valid, maybe empty
        assert list(frame.columns)[:3] == ["algo", "run", "seed"]


def test_first_sigint_exits_within_seconds(tmp_path):
    _check_interrupted(tmp_path, *_interrupt(tmp_path, 0.5))


@pytest.mark.parametrize("offset", SIGINT_OFFSETS[::2])
def test_sigint_during_start_up_exits_cleanly(tmp_path, offset):
    """Ctrl-C at every phase of start-up: 130 within seconds, no traceback from any process."""
    _check_interrupted(tmp_path, *_interrupt(tmp_path, offset))


@pytest.mark.slow
def test_fifty_sigints_during_pool_start_up(tmp_path):
    """The issue's 50 SIGINTs (3 hung, 1 printed a traceback before): all exit 130, cleanly.

    The hang (about 1 in 50) was Python's exit handler joining the pool's manager thread without a
    timeout; kac-bench now ends with os._exit(130) after an interrupt (cli.console_main). The 50
    commands run CONCURRENT_SIGINTS at a time (each waits mostly for its start-up and its offset):
    each is still signalled at its own offset after its own config.json."""
    from concurrent.futures import ThreadPoolExecutor

    def one(i):
        out = tmp_path / f"run{i}"
        _check_interrupted(out, *_interrupt(out, SIGINT_OFFSETS[i % len(SIGINT_OFFSETS)] + 0.01 * i))

    with ThreadPoolExecutor(CONCURRENT_SIGINTS) as pool:
        for done in pool.map(one, range(50)):  # re-raises the first failure
            assert done is None


def test_a_swallowed_keyboard_interrupt_still_exits_130(tmp_path, monkeypatch, capsys):
    """A KeyboardInterrupt that a finalizer swallowed ("Exception ignored in ...") is not lost."""
    from kac_gym.benchmarks import interrupts

    real = execution.iter_results

    def swallowing(*args, **kwargs):
        for i, result in enumerate(real(*args, **kwargs)):
            if i == 0:
                try:
                    interrupts._handler(signal.SIGINT, None)  # what a SIGINT does ...
                except KeyboardInterrupt:
                    pass  # ... and what a __del__ does with it
            yield result

    monkeypatch.setattr(execution, "iter_results", swallowing)
    assert run_cli(*KAC_ONLY, "--out", tmp_path) == 130
    assert "interrupted" in capsys.readouterr().err


# ----------------------------------------------------------------------------- item 6

def test_negative_seed_is_a_usage_error(tmp_path, capsys):
    assert "--seed must be in" in usage_error(capsys, *KAC_ONLY, "--seed", -1, "--out", tmp_path)


@pytest.mark.parametrize("config", ["[]", '{"format": 1, "commands": {"cartpole": 5}}',
                                    '{"format": 1, "commands": []}', "{", "\udcff"])
def test_malformed_config_json_is_a_usage_error(tmp_path, capsys, config):
    (tmp_path / "config.json").write_bytes(config.encode("utf-8", "surrogateescape"))
    assert "config.json" in usage_error(capsys, *KAC_ONLY, "--out", tmp_path)


@pytest.mark.parametrize("content", [b"algo,run\n", b"\xff\xfe\x00garbage\n"])
def test_foreign_csv_is_a_usage_error(tmp_path, capsys, content):
    run_cli(*KAC_ONLY, "--out", tmp_path)
    (tmp_path / "cartpole_runs.csv").write_bytes(content)
    assert "choose another --out" in usage_error(capsys, *KAC_ONLY, "--out", tmp_path)


def test_sweep_file_errors_are_usage_errors(tmp_path, capsys):
    bad_utf8 = tmp_path / "bad.toml"
    bad_utf8.write_bytes(b'protocol = "cartpole"\nname = "\xff"\n')
    assert "UTF-8" in usage_error(capsys, "sweep", bad_utf8, "--out", tmp_path / "o1", "--quiet")
    huge = tmp_path / "huge.toml"
    huge.write_text(f'protocol = "cartpole"\nruns = {2**70}\n')
    assert "runs must be <=" in usage_error(capsys, "sweep", huge, "--out", tmp_path / "o2", "--quiet")
    huge_m = tmp_path / "huge_m.toml"
    huge_m.write_text('protocol = "cartpole"\nruns = 1\nalgos = ["kac"]\n'
                      f'[[point]]\nname = "big"\nkac.n_partitions = {2**70}\n')
    assert "n_partitions" in usage_error(capsys, "sweep", huge_m, "--out", tmp_path / "o3", "--quiet")


def test_huge_agent_arg_is_a_usage_error(tmp_path, capsys):
    err = usage_error(capsys, *KAC_ONLY, "--agent-arg", f"n_partitions={3 * 2**60}", "--out", tmp_path)
    assert "n_partitions" in err


def test_bad_env_constant_is_a_usage_error(tmp_path, capsys):
    assert "bad --env-arg" in usage_error(capsys, *KAC_ONLY, "--env-arg", "x_threshold=-1",
                                     "--out", tmp_path)


# ----------------------------------------------------------------------------- item 7

@pytest.mark.parametrize("address", ["not an address", "localhost:99999", "host:", ":123",
                                     "ray://a b:1"])
def test_malformed_address_is_a_usage_error(tmp_path, capsys, address):
    pytest.importorskip("ray")
    err = usage_error(capsys, *KAC_ONLY, "--backend", "ray", "--address", address, "--out", tmp_path)
    assert "--address" in err


def test_unreachable_address_is_a_usage_error_within_the_timeout(tmp_path, capsys):
    pytest.importorskip("ray")
    with socket.socket() as sock:  # a port with nothing listening
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    start = time.perf_counter()
    err = usage_error(capsys, *KAC_ONLY, "--backend", "ray", "--address", f"127.0.0.1:{port}",
                 "--out", tmp_path)
    assert "no Ray cluster answers" in err
    assert time.perf_counter() - start < 30


def test_local_ray_cluster_binds_to_localhost(monkeypatch):
    ray = pytest.importorskip("ray")
    seen = {}

    class Stop(Exception):
        pass

    def fake_init(**kwargs):
        seen.update(kwargs)
        raise Stop

    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", fake_init)
    with pytest.raises(Stop):
        next(execution._iter_ray(None, {}, iter([None]), 1, None))
    assert seen["_node_ip_address"] == "127.0.0.1"
    assert seen["include_dashboard"] is False


def test_address_without_ray_backend_is_a_usage_error(tmp_path, capsys):
    assert "--address needs --backend ray" in usage_error(capsys, *KAC_ONLY, "--address", "auto",
                                                     "--out", tmp_path)
