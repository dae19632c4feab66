"""Hostile and corrupt model files (issue 10, items 1, 3, 4, 5, 6, 7) and file-object save / load."""

import io
import os
import stat
import subprocess
import sys
import threading

import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, BaseAgent, CorruptModelError, FastAHCAgent, KACAgent
from kac_gym.agents.api import serialization
from model_files import build_zip, edit_data, load_array, npy_bytes, saved_members


@pytest.fixture(scope="module")
def kac_members():
    return saved_members("kac")


def _load_bytes(raw: bytes):
    return BaseAgent.load(io.BytesIO(raw))


# ----------------------------------------------------------------------------- file objects

@pytest.mark.parametrize("cls", [KACAgent, FastAHCAgent, ACAgent])
def test_bytesio_round_trip(cls):
    agent = cls("KACCartPole-v0", seed=3).learn(500)
    buf = io.BytesIO()
    assert agent.save(buf) is buf
    buf.seek(0)
    loaded = cls.load(buf)
    for name in ("w", "v", "P", "p_diag", "trace"):
        np.testing.assert_array_equal(getattr(agent, name), getattr(loaded, name))
    obs = np.array([0.01, -0.02, 0.01, 0.0])
    np.testing.assert_array_equal(agent.predict(obs)[0], loaded.predict(obs)[0])
    assert loaded.hyperparameters == agent.hyperparameters


def test_open_file_round_trip(tmp_path):
    agent = KACAgent("KACCartPole-v0", seed=1)
    with open(tmp_path / "m.bin", "wb") as fh:
        agent.save(fh)
    with open(tmp_path / "m.bin", "rb") as fh:
        loaded = KACAgent.load(fh)
    np.testing.assert_array_equal(agent.P, loaded.P)


# ----------------------------------------------------------------------------- item 1

def test_edited_huge_n_partitions_is_refused_not_a_segfault(kac_members):
    """The old code loaded this file and segfaulted at the first predict."""
    members = edit_data(kac_members, lambda d: d["hyperparameters"].update(n_partitions=3 * 2**60))
    with pytest.raises(CorruptModelError, match="n_partitions") as info:
        _load_bytes(build_zip(members))
    assert info.value.member == "data.json"


# ----------------------------------------------------------------------------- item 3

def test_dev_zero_is_refused_without_reading():
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero")
    with pytest.raises(CorruptModelError, match="not a regular file"):
        KACAgent.load("/dev/zero")


def test_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "model.zip"
    os.mkfifo(fifo)
    outcome = {}

    def target():
        try:
            KACAgent.load(fifo)
        except CorruptModelError as exc:
            outcome["error"] = exc

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(timeout=10)
    if thread.is_alive():  # unblock the old code's open() so the test process can end
        with open(fifo, "wb"):
            pass
        pytest.fail("load() of a FIFO blocked")
    assert "not a regular file" in str(outcome["error"])


def test_directory_is_refused(tmp_path):
    (tmp_path / "d.zip").mkdir()
    with pytest.raises(CorruptModelError, match="directory"):
        KACAgent.load(tmp_path / "d.zip")


# ----------------------------------------------------------------------------- item 4

@pytest.mark.parametrize("name", ["w", "v", "P"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_arrays_are_refused(kac_members, name, bad):
    array = load_array(kac_members, name).copy()
    array.flat[0] = bad
    members = {**kac_members, f"arrays/{name}.npy": npy_bytes(array)}
    with pytest.raises(CorruptModelError, match="inf or NaN") as info:
        _load_bytes(build_zip(members))
    assert info.value.member == f"arrays/{name}.npy"


def test_asymmetric_and_indefinite_P_are_refused(kac_members):
    P = load_array(kac_members, "P").copy()
    asym = P.copy()
    asym[0, 1] += 1.0
    with pytest.raises(CorruptModelError, match="not symmetric"):
        _load_bytes(build_zip({**kac_members, "arrays/P.npy": npy_bytes(asym)}))
    indefinite = P.copy()
    indefinite[0, 0] = -1.0
    with pytest.raises(CorruptModelError, match="not positive definite"):
        _load_bytes(build_zip({**kac_members, "arrays/P.npy": npy_bytes(indefinite)}))


def test_negative_diagonal_variance_is_refused():
    members = saved_members("kac", covariance="diagonal")
    p_diag = load_array(members, "p_diag").copy()
    p_diag[0] = -1.0
    with pytest.raises(CorruptModelError, match="negative variance"):
        _load_bytes(build_zip({**members, "arrays/p_diag.npy": npy_bytes(p_diag)}))


# ----------------------------------------------------------------------------- item 5

def test_critic_cells_edit_is_refused_before_allocating(kac_members):
    """critic_cells = 50000 would allocate an 18.6 GiB P before the shape check."""
    members = edit_data(kac_members, lambda d: d["hyperparameters"].update(critic_cells=50000))
    with pytest.raises(CorruptModelError, match="8192"):
        _load_bytes(build_zip(members))


def test_array_header_is_checked_before_its_data(kac_members):
    """A header claiming 2**40 elements is refused from its header (no 8 TiB read)."""
    header = npy_bytes(np.zeros(3))
    fake = header.replace(b"(3,)", b"(1099511627776,)")
    with pytest.raises(CorruptModelError, match="shape") as info:
        _load_bytes(build_zip({**kac_members, "arrays/w.npy": fake}))
    assert info.value.member == "arrays/w.npy"


def test_member_count_and_size_caps(kac_members, monkeypatch):
    many = {**kac_members, **{f"junk{i}": b"" for i in range(serialization.MAX_MEMBERS)}}
    with pytest.raises(CorruptModelError, match="members"):
        _load_bytes(build_zip(many))
    monkeypatch.setattr(serialization, "MAX_JSON_BYTES", 100)
    with pytest.raises(CorruptModelError, match="data.json.*cap"):
        _load_bytes(build_zip(kac_members))


def test_file_size_cap(tmp_path, monkeypatch):
    path = KACAgent("KACCartPole-v0", seed=0).save(tmp_path / "a.zip")
    monkeypatch.setattr(serialization, "MAX_FILE_BYTES", 1000)
    with pytest.raises(CorruptModelError, match="cap"):
        KACAgent.load(path)
    with pytest.raises(CorruptModelError, match="cap"):
        KACAgent.load(io.BytesIO(path.read_bytes()))


# ----------------------------------------------------------------------------- item 6

def test_dtype_mismatch_names_the_dtype(kac_members):
    w = load_array(kac_members, "w").astype(np.float32)
    with pytest.raises(CorruptModelError, match="float32"):
        _load_bytes(build_zip({**kac_members, "arrays/w.npy": npy_bytes(w)}))


def test_bad_npy_header_gives_no_allow_pickle_advice(kac_members):
    bad = npy_bytes(np.zeros(80)).replace(b"'descr': '<f8'", b"'descr': [('a', 'O')]")
    with pytest.raises(CorruptModelError) as info:
        _load_bytes(build_zip({**kac_members, "arrays/w.npy": bad}))
    assert "allow_pickle" not in str(info.value)
    huge_header = b"\x93NUMPY\x01\x00" + b"\xff\xff" + b" " * 65535
    with pytest.raises(CorruptModelError) as info:
        _load_bytes(build_zip({**kac_members, "arrays/w.npy": huge_header}))
    assert "allow_pickle" not in str(info.value)


@pytest.mark.parametrize("raw", [
    b"PK\x05\x06" + b"\x00" * 18,                       # an empty zip
    b"PK\x03\x04" + b"\xff" * 200,                     # a broken local header
    b"\x00" * 1000,
])
def test_garbage_raises_corrupt_model_error(raw):
    with pytest.raises(CorruptModelError):
        _load_bytes(raw)


def test_unsupported_compression_is_a_corrupt_model_error(kac_members):
    raw = bytearray(build_zip(kac_members))
    # compression method of every local and central header -> 99 (AES, not supported)
    for sig, offset in ((b"PK\x03\x04", 8), (b"PK\x01\x02", 10)):
        start = 0
        while (start := raw.find(sig, start)) != -1:
            raw[start + offset:start + offset + 2] = (99).to_bytes(2, "little")
            start += 4
    with pytest.raises(CorruptModelError):
        _load_bytes(bytes(raw))


def test_malformed_data_json_fields(kac_members):
    for edit in (lambda d: d.update(rng_state={"bit_generator": "MT19937"}),
                 lambda d: d.update(num_timesteps=10**400),
                 lambda d: d.update(hyperparameters=[1, 2]),
                 lambda d: d["observation_space"].update(dtype="object"),
                 lambda d: d["observation_space"].update(shape=[10**9]),
                 lambda d: d.update({"class": ["KACAgent"]})):
        with pytest.raises(CorruptModelError, match="data.json"):
            _load_bytes(build_zip(edit_data(kac_members, edit)))
    deep = {**kac_members, "data.json": b"[" * 100_000}
    with pytest.raises(CorruptModelError, match="data.json"):
        _load_bytes(build_zip(deep))


# ----------------------------------------------------------------------------- item 7

def test_new_file_gets_the_umask_mode(tmp_path):
    old = os.umask(0o027)
    try:
        path = KACAgent("KACCartPole-v0", seed=0).save(tmp_path / "a.zip")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o640


def test_replacing_keeps_the_old_mode(tmp_path):
    path = KACAgent("KACCartPole-v0", seed=0).save(tmp_path / "a.zip")
    path.chmod(0o604)
    KACAgent("KACCartPole-v0", seed=1).save(path)
    assert stat.S_IMODE(path.stat().st_mode) == 0o604


def test_save_follows_a_symlink(tmp_path):
    real = KACAgent("KACCartPole-v0", seed=0).save(tmp_path / "real.zip")
    link = tmp_path / "link.zip"
    link.symlink_to(real)
    agent = KACAgent("KACCartPole-v0", seed=5)
    agent.save(link)
    assert link.is_symlink()
    assert KACAgent.load(real).seed == 5


def test_temp_file_of_a_killed_save_is_cleaned_at_the_next_save(tmp_path):
    code = (
        "import os, numpy as np, kac_gym\n"
        "from kac_gym.agents import KACAgent\n"
        "a = KACAgent('KACCartPole-v0', seed=0)\n"
        "def die(*args, **kwargs): os._exit(9)\n"
        "np.save = die\n"
        f"a.save({str(tmp_path / 'a.zip')!r})\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    subprocess.run([sys.executable, "-c", code], env=env, timeout=120)
    leftovers = list(tmp_path.glob(".a.zip.*.tmp"))
    assert leftovers, "the killed save should have left its temporary file"
    KACAgent("KACCartPole-v0", seed=0).save(tmp_path / "a.zip")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.zip"]


def test_folder_is_fsynced_after_the_rename(tmp_path, monkeypatch):
    from kac_gym import atomic_write

    synced = []
    monkeypatch.setattr(atomic_write, "_fsync_dir", lambda folder: synced.append(folder))
    KACAgent("KACCartPole-v0", seed=0).save(tmp_path / "a.zip")
    assert synced == [tmp_path]


def test_a_small_file_declaring_a_large_agent_is_refused_before_allocating(kac_members):
    """actor_cells = critic_cells = 2^24 (the cap) with the saved 2 KB arrays: refused by the declared
    member sizes, before 2 x 128 MiB of weights (and the scratch) are allocated."""
    import tracemalloc

    members = edit_data(kac_members, lambda d: d["hyperparameters"].update(
        hashing="hash", actor_cells=2**24, critic_cells=2**24, covariance="diagonal"))
    tracemalloc.start()
    with pytest.raises(CorruptModelError, match=r"arrays/w.npy.*fewer than the 134217728 .* 16777216 float64"):
        _load_bytes(build_zip(members))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 32 * 2**20
    missing = {k: v for k, v in members.items() if k != "arrays/v.npy"}
    members["arrays/w.npy"] = npy_bytes(np.zeros(2**24))  # a w of the declared size, but no v
    with pytest.raises(CorruptModelError, match=r"arrays/v.npy.*is missing"):
        _load_bytes(build_zip({**missing, "arrays/w.npy": members["arrays/w.npy"]}))


@pytest.mark.parametrize("algo", ["fast-ahc", "kac"])
def test_declared_P_is_checked_before_allocating(algo):
    """critic_cells = 8192 in a tiny file allocated P (512 MiB) before it was refused (issue 30, case 10)."""
    import tracemalloc

    members = edit_data(saved_members(algo, steps=10),
                        lambda d: d["hyperparameters"].update(critic_cells=8192))
    raw = build_zip(members)
    tracemalloc.start()
    try:
        with pytest.raises(CorruptModelError, match="declares") as info:
            _load_bytes(raw)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert info.value.member == "arrays/P.npy"
    assert peak < 64 * 2**20, peak
