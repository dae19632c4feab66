"""CMAC tile coder: ranges, address modes, compiled vs reference, validation."""

import numpy as np
import pytest

from kac_gym.agents.kernels.cmac import (
    CMAC,
    HASH_HASH,
    HASH_MIXED_RADIX,
    HASH_NONE,
    HASH_PAPER,
    HASHING_MODES,
    asymmetric_offsets,
    cmac_active_cells,
    cmac_active_cells_reference,
    tile_indices_reference,
    uniform_offsets,
)

LOW = np.array([-2.4, -3.0, -0.21, -2.5])
HIGH = np.array([2.4, 3.0, 0.21, 2.5])
MODES = list(HASHING_MODES)


def _random_obs(rng, count, low=LOW, high=HIGH):
    """Observations spread over 1.5x the box, so some fall outside it."""
    centre, half = (low + high) / 2, (high - low) / 2
    return centre + 1.5 * half * rng.uniform(-1.0, 1.0, size=(count, low.shape[0]))


def _cells(obs, low, high, offsets, M, N, mode):
    out = np.empty(offsets.shape[0], dtype=np.int64)
    cmac_active_cells(obs, low, high, offsets, M, N, mode, out)
    return out


def _decode_none(cells, C, n, M):
    """Invert hashing='none': cell -> (tiling j, tile indices a(1..n))."""
    tiles = np.empty((C, n), dtype=np.int64)
    for j, cell in enumerate(cells):
        assert cell // (M + 1) ** n == j
        rest = cell % (M + 1) ** n
        for i in range(n):
            tiles[j, i] = rest % (M + 1)
            rest //= M + 1
    return tiles


def test_offsets_helpers():
    np.testing.assert_array_equal(uniform_offsets(4, 2), [[0, 0], [0.25, 0.25], [0.5, 0.5], [0.75, 0.75]])
    expected = np.array([[(j * (2 * i + 1)) % 4 for i in range(4)] for j in range(4)]) / 4
    np.testing.assert_array_equal(asymmetric_offsets(4, 4), expected)
    np.testing.assert_array_equal(asymmetric_offsets(4, 4)[1], [0.25, 0.75, 0.25, 0.75])
    for offsets in (uniform_offsets(7, 3), asymmetric_offsets(7, 3)):
        assert offsets.dtype == np.float64 and offsets.shape == (7, 3)
        assert np.all((offsets >= 0) & (offsets < 1))


@pytest.mark.parametrize("tilings", ["uniform", "asymmetric"])
@pytest.mark.parametrize("hashing", MODES)
def test_indices_in_range_and_kernel_equals_reference(hashing, tilings):
    rng = np.random.default_rng(0)
    cmac = CMAC(LOW, HIGH, M=7, C=4, N=None if hashing == "none" else 30, hashing=hashing, tilings=tilings)
    expected = np.empty(cmac.C, dtype=np.int64)
    for obs in _random_obs(rng, 500):
        cells = cmac.active_cells(obs)
        assert cells.dtype == np.int64 and cells.shape == (4,)
        assert np.all((cells >= 0) & (cells < cmac.num_cells))
        cmac_active_cells_reference(obs, cmac.low, cmac.high, cmac.offsets, cmac.M, cmac.N, cmac.mode, expected)
        np.testing.assert_array_equal(cells, expected)


def test_tile_indices_cover_0_to_M_and_are_guarded_at_the_edge():
    M, n, C = 5, 3, 3
    low, high = np.zeros(n), np.array([1.0, 0.3, 7.1])
    offsets = np.full((C, n), 0.9999999999999999)  # largest float below 1
    offsets[0] = 0.0
    N = C * (M + 1) ** n
    for obs in (high, high + 10.0, np.nextafter(high, 0.0), low, low - 3.0):
        tiles = _decode_none(_cells(obs, low, high, offsets, M, N, HASH_NONE), C, n, M)
        np.testing.assert_array_equal(tiles, tile_indices_reference(obs, low, high, offsets, M))
        assert tiles.min() >= 0 and tiles.max() <= M
    np.testing.assert_array_equal(_decode_none(_cells(high, low, high, offsets, M, N, HASH_NONE), C, n, M), M)
    np.testing.assert_array_equal(_decode_none(_cells(low, low, high, offsets, M, N, HASH_NONE), C, n, M)[0], 0)


def test_none_mode_decodes_to_the_reference_tile_indices():
    rng = np.random.default_rng(1)
    M, C = 7, 4
    offsets = asymmetric_offsets(C, 4)
    N = C * (M + 1) ** 4
    for obs in _random_obs(rng, 200):
        cells = _cells(obs, LOW, HIGH, offsets, M, N, HASH_NONE)
        np.testing.assert_array_equal(_decode_none(cells, C, 4, M), tile_indices_reference(obs, LOW, HIGH, offsets, M))


def test_mixed_radix_with_enough_cells_equals_none():
    rng = np.random.default_rng(2)
    M, C = 4, 3
    offsets = uniform_offsets(C, 4)
    N = C * (M + 1) ** 4
    for obs in _random_obs(rng, 200):
        np.testing.assert_array_equal(_cells(obs, LOW, HIGH, offsets, M, N, HASH_MIXED_RADIX),
                                      _cells(obs, LOW, HIGH, offsets, M, N, HASH_NONE))


def test_paper_mode_is_eq15_as_printed_and_depends_only_on_the_tile_sum():
    rng = np.random.default_rng(3)
    M, C, N, n = 7, 4, 30, 4
    offsets = uniform_offsets(C, n)
    constant = sum(M**i for i in range(n))  # sum_i M^(i-1), i = 1..n
    for obs in _random_obs(rng, 300):
        cells = _cells(obs, LOW, HIGH, offsets, M, N, HASH_PAPER)
        tiles = tile_indices_reference(obs, LOW, HIGH, offsets, M)
        np.testing.assert_array_equal(cells, (tiles.sum(axis=1) + constant) % N)
    # tile-centre observations whose indices are permutations (same sum) collide
    low, high = np.zeros(3), np.ones(3)
    centre = lambda a: (np.array(a) + 0.5) / M  # noqa: E731
    one_tiling = np.zeros((1, 3))
    a = _cells(centre([1, 2, 6]), low, high, one_tiling, M, N, HASH_PAPER)
    b = _cells(centre([6, 1, 2]), low, high, one_tiling, M, N, HASH_PAPER)
    c = _cells(centre([3, 3, 3]), low, high, one_tiling, M, N, HASH_PAPER)
    d = _cells(centre([3, 3, 4]), low, high, one_tiling, M, N, HASH_PAPER)
    assert a[0] == b[0] == c[0] != d[0]
    assert a[0] == (9 + 1 + 7 + 49) % N


def test_hash_mode_is_deterministic_and_spreads():
    # golden values: the hash must not change across processes or versions
    cmac = CMAC(LOW, HIGH, M=7, C=4, N=1000003, hashing="hash")
    np.testing.assert_array_equal(cmac.active_cells([0.1, -0.2, 0.03, 1.0]), [387989, 523839, 795571, 275370])
    small = CMAC(LOW, HIGH, M=7, C=4, N=30, hashing="hash")
    rng = np.random.default_rng(4)
    used = np.concatenate([small.active_cells(obs) for obs in _random_obs(rng, 300)])
    assert np.unique(used).size == 30
    # distinct tilings of the same point rarely collide
    assert len(set(cmac.active_cells(np.zeros(4)).tolist())) == 4


def test_class_properties():
    cmac = CMAC(LOW, HIGH, M=7, C=4, hashing="none", tilings="asymmetric")
    assert cmac.n == 4 and cmac.num_cells == cmac.N == 4 * 8**4
    assert cmac.mode == HASH_NONE and CMAC(LOW, HIGH, 7, 4, 30).mode == HASH_PAPER
    assert CMAC(LOW, HIGH, 7, 4, 30, hashing="hash").mode == HASH_HASH
    np.testing.assert_array_equal(cmac.offsets, asymmetric_offsets(4, 4))
    for array in (cmac.low, cmac.high, cmac.offsets):
        assert array.dtype == np.float64 and not array.flags.writeable
    assert "hashing='none'" in repr(cmac)
    assert CMAC(LOW, HIGH, 7, 4, N=4 * 8**4, hashing="none").N == 4 * 8**4


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"M": 0}, "M"),
        ({"M": 2.5}, "M"),
        ({"C": -1}, "C"),
        ({"C": True}, "C"),
        ({"N": 0}, "N"),
        ({"N": None}, "N"),
        ({"hashing": "none", "N": 31}, "N"),
        ({"low": [0.0, 0.0], "high": [1.0, 1.0, 1.0]}, "high"),
        ({"low": [0.0, 1.0], "high": [1.0, 1.0]}, "low"),
        ({"low": [0.0, np.inf], "high": [1.0, 1.0]}, "low"),
        ({"high": [[1.0, 1.0]]}, "high"),
        ({"low": "abc"}, "low"),
        ({"hashing": "tiles3"}, "hashing"),
        ({"tilings": "random"}, "tilings"),
    ],
)
def test_class_validation_names_the_argument(kwargs, name):
    args = {"low": [0.0, 0.0], "high": [1.0, 1.0], "M": 7, "C": 4, "N": 30} | kwargs
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        CMAC(**args)


def test_active_cells_validates_obs():
    cmac = CMAC([0.0, 0.0], [1.0, 1.0], 7, 4, 30)
    with pytest.raises(ValueError, match="obs"):
        cmac.active_cells([0.5])
    with pytest.raises(ValueError, match="obs"):
        cmac.active_cells([0.5, np.nan])
    assert cmac.active_cells(np.array([0.5, 0.5], dtype=np.float32)).shape == (4,)


@pytest.mark.parametrize("hashing", ["paper", "mixed_radix", "hash"])
@pytest.mark.parametrize(("M", "N", "n"), [(50, 7, 3), (7, 2**40 + 3, 4), (3, 1, 2), (9, 97, 12),
                                           (9, 4096, 4), (7, 2**40, 4), (5, 2, 3)])  # powers of two: a mask
def test_kernel_equals_reference_for_unusual_sizes(hashing, M, N, n):
    rng = np.random.default_rng(5)
    low, high = -np.ones(n), np.ones(n)
    offsets = asymmetric_offsets(5, n)
    expected = np.empty(5, dtype=np.int64)
    for obs in _random_obs(rng, 100, low, high):
        cells = _cells(obs, low, high, offsets, M, N, HASHING_MODES[hashing])
        cmac_active_cells_reference(obs, low, high, offsets, M, N, HASHING_MODES[hashing], expected)
        np.testing.assert_array_equal(cells, expected)
        assert np.all((cells >= 0) & (cells < N))


@pytest.mark.parametrize("sizes", [(80, 30), (4096, 30), (64, 4096)])  # a power of two: the hash's mask
@pytest.mark.parametrize("tilings", ["uniform", "asymmetric"])
@pytest.mark.parametrize("hashing", MODES)
def test_pair_kernel_equals_two_cmacs(hashing, tilings, sizes):
    """cmac_active_cells_pair (shared tiles) == two cmac_active_cells calls == reference."""
    from kac_gym.agents.kernels.cmac import (
        cmac_active_cells_pair,
        cmac_active_cells_pair_reference,
        cmac_address_constant,
    )

    rng = np.random.default_rng(11)
    C, M = 5, 7
    offsets = uniform_offsets(C, 4) if tilings == "uniform" else asymmetric_offsets(C, 4)
    mode = HASHING_MODES[hashing]
    N_a, N_c = sizes if hashing != "none" else (C * (M + 1) ** 4,) * 2
    addr_const_a, addr_const_c = cmac_address_constant(M, 4, N_a, mode), cmac_address_constant(M, 4, N_c, mode)
    out_a, out_c = np.empty(C, dtype=np.int64), np.empty(C, dtype=np.int64)
    ref_a, ref_c = np.empty(C, dtype=np.int64), np.empty(C, dtype=np.int64)
    for obs in _random_obs(rng, 300):
        cmac_active_cells_pair(obs, LOW, HIGH, offsets, M, N_a, N_c, mode, addr_const_a, addr_const_c, out_a, out_c)
        cmac_active_cells_pair_reference(obs, LOW, HIGH, offsets, M, N_a, N_c, mode, addr_const_a, addr_const_c, ref_a, ref_c)
        np.testing.assert_array_equal(out_a, ref_a)
        np.testing.assert_array_equal(out_c, ref_c)
        np.testing.assert_array_equal(out_a, _cells(obs, LOW, HIGH, offsets, M, N_a, mode))
        np.testing.assert_array_equal(out_c, _cells(obs, LOW, HIGH, offsets, M, N_c, mode))


@pytest.mark.parametrize("hashing", MODES)
@pytest.mark.parametrize(("M", "N", "n"), [(50, 7, 3), (7, 2**40 + 3, 4), (3, 1, 2), (9, 97, 12)])
def test_address_constant(hashing, M, N, n):
    from kac_gym.agents.kernels.cmac import cmac_address_constant

    mode = HASHING_MODES[hashing]
    expected = {"paper": sum(M**i for i in range(n)) % N, "mixed_radix": (M + 1) ** n % N}.get(hashing, 0)
    assert cmac_address_constant(M, n, N, mode) == expected
