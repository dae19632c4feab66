"""Bounded memory for hostile file objects and sweep files (issue 19, item 2).

Cases that grew without bound before (``load(open('/dev/zero', 'rb'))``: 5.1 GB in 11 s; a
10^9-point sweep grid: 3.2 GB) run in a subprocess with an address-space limit and a timeout,
so a regression fails the test instead of exhausting the machine.
"""

import io
import os
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import pytest

import kac_gym  # noqa: F401
from bench_helpers import usage_error
from kac_gym.agents import CorruptModelError, KACAgent
from kac_gym.agents import serialization
from kac_gym.benchmarks.sweep import config as sweep_config

ROOT = Path(__file__).resolve().parent.parent
#: address-space limit of the subprocesses (numba + numpy + gymnasium need well under this)
LIMIT_BYTES = 3 * 2**30


def _limited(code: str, timeout: float = 120) -> subprocess.CompletedProcess:
    prelude = (f"import resource\nresource.setrlimit(resource.RLIMIT_AS, ({LIMIT_BYTES}, {LIMIT_BYTES}))\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "tests")])}
    return subprocess.run([sys.executable, "-c", prelude + textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout, env=env, cwd=ROOT)


@pytest.fixture(scope="module")
def model_bytes():
    buf = io.BytesIO()
    KACAgent("KACCartPole-v0", seed=0).learn(100).save(buf)
    return buf.getvalue()


# ----------------------------------------------------------------------------- load() of file objects

def test_dev_zero_as_a_file_object_is_refused_without_reading():
    proc = _limited("""
        import kac_gym
        from kac_gym.agents import KACAgent, CorruptModelError
        for device in ("/dev/zero", "/dev/urandom"):
            try:
                KACAgent.load(open(device, "rb"))
            except CorruptModelError as exc:
                print(exc)
    """)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.count("is a device") == 2


class Endless(io.RawIOBase):
    """A non-seekable stream of zeros without end; counts the bytes handed out."""

    def __init__(self):
        super().__init__()
        self.given = 0

    def readable(self):
        return True

    def readinto(self, buffer):
        buffer[:] = bytes(len(buffer))
        self.given += len(buffer)
        return len(buffer)


class LyingSeekable(Endless):
    """Claims to be seekable with size 0 (as /dev/zero does), then reads zeros forever."""

    def seekable(self):
        return True

    def seek(self, offset, whence=0):
        return 0

    def tell(self):
        return 0


def test_an_endless_stream_is_read_through_the_cap_only(monkeypatch):
    monkeypatch.setattr(serialization, "MAX_FILE_BYTES", 3 * 2**20)
    stream = Endless()
    with pytest.raises(CorruptModelError, match="more than the cap"):
        KACAgent.load(stream)
    assert stream.given <= 3 * 2**20 + 1


def test_a_seekable_object_that_lies_about_its_size_is_read_within_it():
    stream = LyingSeekable()
    with pytest.raises(CorruptModelError, match="not a valid zip file"):
        KACAgent.load(stream)
    assert stream.given == 0


def test_a_growing_file_object_is_read_within_its_measured_size(model_bytes):
    """zipfile never sees bytes appended after the size was measured (the window of _CappedView)."""

    class Growing(io.BytesIO):
        def read(self, n=-1):
            return super().read(n) + b"\0" * 1000 if n is None or n < 0 else super().read(n)

    agent = KACAgent.load(Growing(model_bytes))
    assert agent.num_timesteps == 100


def test_a_pipe_is_read_through_the_cap(model_bytes):
    read_end, write_end = os.pipe()

    def feed():
        with os.fdopen(write_end, "wb") as fh:
            for i in range(0, len(model_bytes), 1000):
                fh.write(model_bytes[i:i + 1000])

    writer = threading.Thread(target=feed)
    writer.start()
    with os.fdopen(read_end, "rb") as fh:
        agent = KACAgent.load(fh)
    writer.join()
    assert agent.num_timesteps == 100


def test_file_objects_at_an_offset_and_non_seekable_still_load(model_bytes):
    buf = io.BytesIO(b"junk" + model_bytes)
    buf.seek(4)
    assert KACAgent.load(buf).num_timesteps == 100

    class NoSeek(Endless):
        def __init__(self, data):
            super().__init__()
            self.inner = io.BytesIO(data)

        def readinto(self, buffer):
            data = self.inner.read(len(buffer))
            buffer[: len(data)] = data
            return len(data)

    assert KACAgent.load(NoSeek(model_bytes)).num_timesteps == 100


def test_a_file_object_over_the_cap_is_refused_before_zipfile(monkeypatch, model_bytes):
    monkeypatch.setattr(serialization, "MAX_FILE_BYTES", len(model_bytes) - 1)
    with pytest.raises(CorruptModelError, match="more than the cap"):
        KACAgent.load(io.BytesIO(model_bytes))


# ----------------------------------------------------------------------------- sweep files

SWEEP_HEAD = 'protocol = "cartpole"\nalgos = ["kac"]\nruns = 1\nmax_trials = 2\nsuccess_steps = 10\n'


def test_a_billion_point_grid_is_refused_before_expansion(tmp_path):
    values = ", ".join(str(0.001 * i) for i in range(1000))
    path = tmp_path / "huge.toml"
    path.write_text(SWEEP_HEAD + f"[grid]\nagent.alpha = [{values}]\nkac.beta = [{values}]\n"
                    f"agent.gamma = [{', '.join(str(0.5 + 0.0004 * i) for i in range(1000))}]\n")
    proc = _limited(f"""
        import sys
        from kac_gym.benchmarks.cli import main
        sys.exit(main(["sweep", {str(path)!r}, "--out", {str(tmp_path / 'out')!r}, "--quiet"]))
    """, timeout=120)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "1000 x 1000 x 1000 = 1000000000 points, more than the cap of 10000" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("depth", [17, 10_000])
def test_deeply_nested_toml_is_a_usage_error(tmp_path, capsys, depth):
    path = tmp_path / "deep.toml"
    path.write_text(SWEEP_HEAD + "[grid]\nagent.alpha = " + "[" * depth + "]" * depth + "\n")
    err = usage_error(capsys, "sweep", path, "--out", tmp_path / "out", "--quiet")
    assert f"nests arrays or inline tables {depth} deep, more than the cap of 16" in err


def test_nesting_depth_ignores_brackets_in_strings_and_comments():
    text = ('a = "[[[[" # [[[[[[\nb = \'{{{{\'\nc = """\n[[[[[\n"""\nd = [[1, 2], {x = [3]}]\n'
            "[[point]]\ne = 'x\\' # [[[[\n")
    assert sweep_config.toml_nesting_depth(text) == 3


def test_a_sweep_file_over_the_size_cap_is_a_usage_error(tmp_path, capsys):
    path = tmp_path / "big.toml"
    path.write_text(SWEEP_HEAD + "#" * (sweep_config.MAX_SWEEP_FILE_BYTES + 1) + "\n")
    assert "larger than the cap" in usage_error(capsys, "sweep", path, "--out", tmp_path / "o", "--quiet")


def test_a_grid_at_the_cap_is_accepted(tmp_path):
    values = ", ".join(str(0.001 * i) for i in range(100))
    path = tmp_path / "cap.toml"
    path.write_text(SWEEP_HEAD + f"[grid]\nagent.alpha = [{values}]\nkac.beta = [{values}]\n")
    assert len(sweep_config.load_sweep(str(path)).points) == 10_000
