"""FIFOs and devices where kac-bench reads a file: a one-line error naming the path, never a hang (issue 30, cases 7, 8)."""

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from kac_gym.benchmarks.bounded_read import FileRefused, check_file, read_bytes

ROOT = Path(__file__).resolve().parents[1]
TINY = ["cartpole", "--runs", "1", "--max-trials", "2", "--success-steps", "20", "--algos", "kac",
        "--workers", "1", "--quiet", "--no-plots"]


def _limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (6 * 2**30, 6 * 2**30))


def kac_bench(*argv, timeout=120):
    """``kac-bench argv`` in a child process (a hang fails the test instead of blocking it)."""
    proc = subprocess.run([sys.executable, "-m", "kac_gym.benchmarks", *map(str, argv)],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT,
                          preexec_fn=_limit_memory, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert "Traceback" not in proc.stderr, proc.stderr
    return proc


#: run in the child of :func:`kac_bench_each`: ``main(argv)`` per argv, its exit code and stderr as JSON
_EACH = """
import contextlib, io, json, sys
from kac_gym.benchmarks.cli import main
results = []
for argv in json.loads(sys.argv[1]):
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    results.append([code, err.getvalue()])
print(json.dumps(results))
"""


def kac_bench_each(*argvs, timeout=120) -> list[tuple[int, str]]:
    """``kac-bench argv`` for each argv, one after the other in one child process (one start-up for
    all; a hang still fails the test): the (exit code, stderr) of each."""
    argvs = [[str(a) for a in argv] for argv in argvs]
    proc = subprocess.run([sys.executable, "-c", _EACH, json.dumps(argvs)], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT, preexec_fn=_limit_memory,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    results = [tuple(r) for r in json.loads(proc.stdout.strip().splitlines()[-1])]
    assert all("Traceback" not in err for _, err in results), results
    return results


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def test_reader_refuses_fifos_devices_directories_and_big_files(tmp_path):
    with pytest.raises(FileRefused, match="FIFO"):
        read_bytes(_fifo(tmp_path / "fifo"), 100)
    with pytest.raises(FileRefused, match="character device"):
        read_bytes("/dev/zero", 100)
    link = tmp_path / "zero"
    link.symlink_to("/dev/zero")
    with pytest.raises(FileRefused, match="character device"):
        check_file(link, 100)
    with pytest.raises(FileRefused, match="directory"):
        read_bytes(tmp_path, 100)
    big = tmp_path / "big"
    big.write_bytes(b"x" * 101)
    with pytest.raises(FileRefused, match="larger than the cap of 100"):
        read_bytes(big, 100)
    assert read_bytes(big, 101) == b"x" * 101


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A finished tiny cart-pole folder."""
    out = tmp_path_factory.mktemp("special") / "out"
    assert kac_bench(*TINY, "--out", out).returncode == 0
    return out


def _copy(folder: Path, to: Path) -> Path:
    to.mkdir()
    for p in folder.iterdir():
        if p.is_file():
            (to / p.name).write_bytes(p.read_bytes())
    return to


def test_sweep_file_fifo(tmp_path):
    proc = kac_bench("sweep", _fifo(tmp_path / "sweep.toml"), "--out", tmp_path / "o", timeout=60)
    assert proc.returncode == 2 and "FIFO" in proc.stderr and "sweep.toml" in proc.stderr


@pytest.mark.parametrize("special", ["fifo", "/dev/zero"])
def test_hyperparams_fifo_and_dev_zero(tmp_path, special):
    pytest.importorskip("stable_baselines3")
    path = _fifo(tmp_path / "h.toml") if special == "fifo" else Path(special)
    proc = kac_bench("sb3", "--env", "cartpole", "--algos", "ppo", "--runs", "1", "--budget", "10",
                     "--hyperparams", path, "--out", tmp_path / "o", timeout=60)
    assert proc.returncode == 2 and str(path) in proc.stderr, proc.stderr
    assert "regular files only" in proc.stderr


@pytest.mark.parametrize("name", ["config.json", "cartpole_runs.csv", "cartpole_trials.csv"])
@pytest.mark.parametrize("special", ["fifo", "/dev/zero"])
def test_output_folder_files(folder, tmp_path, name, special):
    out = _copy(folder, tmp_path / "out")
    (out / name).unlink()
    if special == "fifo":
        _fifo(out / name)
    else:
        (out / name).symlink_to(special)
    for code, err in kac_bench_each([*TINY, "--out", out], ["plot", out], timeout=60):
        assert code == 2 and name in err, err


def test_aggregate_of_a_dev_zero_runs_csv(tmp_path):
    out = tmp_path / "g"
    out.mkdir()
    (out / "config.json").write_text('{"format": 1, "commands": {"gym": {"protocol": '
                                     '{"env": "Pendulum-v1", "budget": 100}}}}')
    (out / "gym_runs.csv").symlink_to("/dev/zero")
    proc = kac_bench("aggregate", out, "--out", tmp_path / "agg", timeout=60)
    assert proc.returncode == 2 and "gym_runs.csv" in proc.stderr, proc.stderr
