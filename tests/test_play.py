"""``kac-bench play``: streamed videos, full disks, bad paths, capped numbers, missing extras
(issue 29 items 4 and 6, issue 30 items 1, 9 and 14)."""

import argparse
import contextlib
import errno
import importlib.util
import os
import re

import pytest
from bench_helpers import run_cli, usage_error

from kac_gym import KACAgent
from kac_gym.benchmarks.option_checks import MAX_SEED, OPTION_CAPS
from kac_gym.benchmarks.cli import build_parser

needs_video = pytest.mark.skipif(
    importlib.util.find_spec("av") is None or importlib.util.find_spec("pygame") is None,
    reason="needs the video extra (PyAV, pygame-ce)")


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    """An (untrained) cart-pole agent's model file: it plays, and that is all these tests need."""
    path = tmp_path_factory.mktemp("play") / "kac.zip"
    KACAgent("KACCartPole-v0", seed=0).save(path)
    return path


def _frames(path) -> int:
    import av

    with av.open(str(path)) as container:
        return sum(1 for _ in container.decode(video=0))


def _play(model, *argv):
    return ("play", model, "--env", "KACCartPoleSurvival-v0", "--max-episode-steps", 50, *argv)


@needs_video
def test_video_is_a_whole_mp4_without_false_warnings(model, tmp_path, capsys):
    folder = tmp_path / "videos"
    folder.mkdir()  # an empty folder that exists: RecordVideo warned "Overwriting existing videos"
    assert run_cli(*_play(model, "--video", folder, "--episodes", 2)) == 0
    out, err = capsys.readouterr()
    assert sorted(p.name for p in folder.iterdir()) == ["kac-episode-0.mp4", "kac-episode-1.mp4"]
    lengths = [int(m) for m in re.findall(r"length (\d+), \w+, video ", out)]
    assert len(lengths) == 2
    for i, length in enumerate(lengths):  # playable: the reset's frame and one per step
        assert _frames(folder / f"kac-episode-{i}.mp4") == length + 1
        assert f"video {folder / f'kac-episode-{i}.mp4'}" in out
    assert "Overwriting" not in err and "\x1b[" not in err and "warn" not in err.lower()
    assert "/50 [" in err and "step/s" in err  # the progress bar (stderr)


@needs_video
def test_frames_are_streamed_to_the_file(tmp_path):
    """Each frame reaches the file as it comes: the temporary file grows inside the block."""
    import numpy as np

    rng = np.random.default_rng(0)
    path = tmp_path / "noise.mp4"
    from kac_gym.benchmarks import video

    with video.mp4_writer(path, fps=50) as write:
        sizes = []
        for _ in range(60):
            write(rng.integers(0, 256, (200, 300, 3), dtype=np.uint8))
            sizes.append(sum(p.stat().st_size for p in tmp_path.glob(".noise.mp4.*.tmp")))
        # past the encoder's look-ahead, every frame adds to the file (noise: ~20 kB a frame)
        assert not path.exists() and sizes[-1] > sizes[-30] > 0
    assert _frames(path) == 60 and not list(tmp_path.glob(".*.tmp"))


@needs_video
def test_odd_frame_sizes_are_padded(tmp_path):
    import numpy as np

    from kac_gym.benchmarks import video

    with video.mp4_writer(tmp_path / "odd.mp4", fps=15) as write:
        for _ in range(3):
            write(np.zeros((101, 151, 3), dtype=np.uint8))
    assert _frames(tmp_path / "odd.mp4") == 3


class _FullDisk:
    """A file whose writes fail with ENOSPC once ``room`` bytes are written (a disk that fills up)."""

    def __init__(self, fh, room: int):
        self.fh, self.room = fh, room

    def write(self, data) -> int:
        if len(data) > self.room:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.room -= len(data)
        return self.fh.write(data)

    def __getattr__(self, name):
        return getattr(self.fh, name)


@needs_video
@pytest.mark.parametrize("room", [0, "half", "all but the index"])
def test_a_full_disk_is_an_error_and_leaves_no_partial_video(model, tmp_path, capsys, monkeypatch,
                                                             room):
    whole = tmp_path / "whole"
    assert run_cli(*_play(model, "--video", whole, "--quiet")) == 0
    size = (whole / "kac-episode-0.mp4").stat().st_size
    capsys.readouterr()
    # fails on the first write, half-way, or on the trailer (the index, MP4's moov atom)
    room = {0: 0, "half": size // 2, "all but the index": size - 64}[room]
    from kac_gym.benchmarks import video

    real_open = video.atomic_open

    @contextlib.contextmanager
    def full_disk(path, mode):
        with real_open(path, mode) as fh:
            yield _FullDisk(fh, room)

    monkeypatch.setattr(video, "atomic_open", full_disk)
    folder = tmp_path / "videos"
    err = usage_error(capsys, *_play(model, "--video", folder, "--quiet"))
    assert err.strip().splitlines()[-1].endswith("(No space left on device); no partial file is left")
    assert f"cannot write the video {folder / 'kac-episode-0.mp4'}" in err
    assert list(folder.iterdir()) == []  # neither the MP4 nor its temporary file


@needs_video
def test_a_full_disk_does_not_replace_an_older_video(model, tmp_path, capsys, monkeypatch):
    folder = tmp_path / "videos"
    folder.mkdir()
    (folder / "kac-episode-0.mp4").write_bytes(b"the older video")
    from kac_gym.benchmarks import video

    real_open = video.atomic_open

    @contextlib.contextmanager
    def full_disk(path, mode):
        with real_open(path, mode) as fh:
            yield _FullDisk(fh, 0)

    monkeypatch.setattr(video, "atomic_open", full_disk)
    usage_error(capsys, *_play(model, "--video", folder, "--quiet"))
    assert (folder / "kac-episode-0.mp4").read_bytes() == b"the older video"


def test_every_missing_extra_is_named_at_once(model, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None)
    err = usage_error(capsys, *_play(model, "--video", tmp_path))
    assert 'needs pygame-ce and av, which are not installed; run: pip install "kac-gym[render,video]"' in err
    err = usage_error(capsys, *_play(model, "--render"))
    assert 'needs pygame-ce, which is not installed; run: pip install "kac-gym[render]"' in err


def test_only_the_missing_extra_is_named(model, tmp_path, capsys, monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "av" else real(name, *a))
    if real("pygame") is None:
        pytest.skip("needs pygame-ce")
    err = usage_error(capsys, *_play(model, "--video", tmp_path))
    assert 'needs av, which is not installed; run: pip install "kac-gym[video]"' in err


@needs_video
@pytest.mark.parametrize("case", ["a file", "under a file", "/proc", "/proc/new", "empty"])
def test_video_folder_errors(model, tmp_path, capsys, case):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    folder, message = {
        "a file": (a_file, f"--video {a_file}: not a folder"),
        "under a file": (a_file / "videos", f"cannot write to --video {a_file / 'videos'}"),
        "/proc": ("/proc", "cannot write to --video /proc"),
        "/proc/new": ("/proc/new", "cannot write to --video /proc/new"),
        "empty": ("", "--video is empty"),
    }[case]
    err = usage_error(capsys, *_play(model, "--video", folder))
    assert message in err
    assert a_file.read_text() == "x"


@needs_video
@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_unwritable_video_folder(model, tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir(mode=0o500)
    assert f"cannot write to --video {folder} (Permission denied)" in usage_error(
        capsys, *_play(model, "--video", folder))


@pytest.mark.parametrize("case", ["folder", "under a file", "/proc", "/proc/self/status",
                                  "/dev/zero"])
def test_model_path_errors(tmp_path, capsys, case):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    path, message = {
        "folder": (tmp_path, "a folder, not a model file"),
        "under a file": (a_file / "m.zip", "no such model file"),
        "/proc": ("/proc", "a folder, not a model file"),
        "/proc/self/status": ("/proc/self/status", "is not a valid zip file"),
        "/dev/zero": ("/dev/zero", "no such model file"),
    }[case]
    last = usage_error(capsys, "play", path, "--env", "KACCartPole-v0").strip().splitlines()[-1]
    assert last.startswith("kac-bench play: error: ") and str(path) in last and message in last
    assert last.count(str(path)) == 1


@pytest.mark.parametrize("argv,message", [
    (["--seed", -1], f"--seed must be in [0, {MAX_SEED}] (got -1)"),
    (["--seed", 2**70], f"--seed must be in [0, {MAX_SEED}] (got {2**70})"),
    (["--seed", MAX_SEED, "--episodes", 2], "--seed + --episodes - 1 must be <="),
    (["--episodes", 10**9], f"--episodes must be <= 10000 (got {10**9})"),
    (["--episodes", 0], "--episodes must be >= 1 (got 0)"),
    (["--max-episode-steps", 10**12], "--max-episode-steps must be <= 4194304"),
    (["--max-episode-steps", 0], "--max-episode-steps must be >= 1 (got 0)"),
])
def test_numbers_are_capped(model, capsys, argv, message):
    assert message in usage_error(capsys, "play", model, "--env", "KACCartPole-v0", *argv)


def test_every_numeric_option_of_play_has_a_cap():
    parser = build_parser("play")
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    numeric = [a.dest for a in sub.choices["play"]._actions if a.type in (int, float)]
    assert sorted(numeric) == ["episodes", "max_episode_steps", "seed"]
    assert all(d in OPTION_CAPS for d in numeric if d != "seed")


def test_help_says_how_to_shorten_a_video(capsys):
    with pytest.raises(SystemExit):
        run_cli("play", "--help")
    text = " ".join(capsys.readouterr().out.split())
    assert "12000 steps on KACCartPole-v0: give a smaller one for a short video" in text


def test_the_extras_play_imports_are_the_packages_extras():
    """RENDER_NEEDS / VIDEO_NEEDS name the packages of pyproject's render and video extras."""
    import tomllib
    from pathlib import Path

    extras = tomllib.loads((Path(__file__).parent.parent / "pyproject.toml").read_text())[
        "project"]["optional-dependencies"]
    from kac_gym.benchmarks import play

    for _, package, extra in play.VIDEO_NEEDS:
        assert any(req.startswith(package) for req in extras[extra]), (package, extra)
