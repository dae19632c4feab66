"""CMAC tile coding: the feature map of the KAC paper (Wang & Zhao 2014, eq. 14-17).

A CMAC (Albus 1975) covers the box ``[low, high]`` of the n inputs with C
tilings. Each tiling splits every input into tiles of width
``w_i = (high_i - low_i) / M`` and is displaced by ``offsets[j, i]`` tile
widths, so an input falls in tile

    a_j(i) = floor((x_i - low_i) / w_i + offsets[j, i]),   0 <= a_j(i) <= M

(M + 1 values, as in the paper's ``0 <= a(i) <= M``; inputs outside
``[low, high]`` are clipped to the edge tiles). Each tiling activates one
physical memory cell ``F_j`` in ``0 .. N-1``; the output is the list of the C
active cells (a cell hit by two tilings appears twice and counts twice), and
the CMAC output is ``f(s) = sum_j W[F_j]`` (eq. 17), never a dense vector.

Address modes
-------------
The paper's hashing equation (15) is ambiguous, and the reading decides
whether anything learns at the paper's small memory sizes (N = 80 / 30), so
all four readings are available (argument ``hashing``):

``"paper"`` (``HASH_PAPER``)
    Eq. (15)-(16) exactly as printed: ``A_j = sum_{i=1..n} [a_j(i) + M^(i-1)]``,
    ``F_j = A_j mod N``. The ``M^(i-1)`` terms are a constant, so the address
    depends only on the *sum* of the tile indices (and not on the tiling):
    a coarse, heavily shared code that generalises along anti-diagonals.
``"mixed_radix"`` (``HASH_MIXED_RADIX``)
    The standard reading (a typo of ``a(i) * M^(i-1)``), with base ``M + 1``
    and a per-tiling term: ``A_j = sum_i a_j(i) (M+1)^(i-1) + j (M+1)^n``,
    ``F_j = A_j mod N``.
``"hash"`` (``HASH_HASH``)
    A pseudo-random hash of ``(j, a_j(1), ..., a_j(n))`` mod N, as in
    Sutton's tiles3: splitmix64 mixing on uint64, deterministic across
    processes and platforms (no Python ``hash()``).
``"none"`` (``HASH_NONE``)
    No hashing: ``F_j = j (M+1)^n + sum_i a_j(i) (M+1)^(i-1)``, which needs
    ``N = C (M+1)^n`` cells.

The addresses are exact integers, computed without int64 overflow (the
caps of :mod:`kac_gym.agents.limits`, checked by ``CMAC``, keep
``N (M+1)`` and ``n M + N`` below ``2^45``): ``"paper"`` adds the tile indices exactly and reduces
``(sum_i a_j(i)) + (sum_i M^(i-1) mod N)`` once; ``"mixed_radix"`` reduces its
terms modulo N as they are added. Only ``"mixed_radix"`` depends on N before
the final reduction, so the actor's and the critic's CMACs (which differ only
in N) share their tiles: ``cmac_active_cells_pair`` computes them once.

The compiled kernel ``cmac_active_cells`` is what the training loops call;
``cmac_active_cells_reference`` is its readable NumPy / Python-int twin, and
``CMAC`` is a small validated class around them.
"""

from __future__ import annotations

import numpy as np

from kac_gym.jit import kernel
from kac_gym.agents.limits import (MAX_CELLS, MAX_OBS_DIM, MAX_PARTITIONS, MAX_TILINGS, check_int,
                                  unhashed_cells)

__all__ = [
    "CMAC",
    "HASHING_MODES",
    "HASH_HASH",
    "HASH_MIXED_RADIX",
    "HASH_NONE",
    "HASH_PAPER",
    "TILINGS",
    "asymmetric_offsets",
    "cmac_active_cells",
    "cmac_active_cells_pair",
    "cmac_active_cells_pair_reference",
    "cmac_active_cells_reference",
    "cmac_address_constant",
    "cmac_cells_from_codes",
    "cmac_tile_codes",
    "tile_indices_reference",
    "uniform_offsets",
]

HASH_PAPER, HASH_MIXED_RADIX, HASH_HASH, HASH_NONE = 0, 1, 2, 3

#: hashing name -> mode constant passed to the kernel
HASHING_MODES = {
    "paper": HASH_PAPER,
    "mixed_radix": HASH_MIXED_RADIX,
    "hash": HASH_HASH,
    "none": HASH_NONE,
}

#: names of the tiling displacement schemes
TILINGS = ("uniform", "asymmetric")

_MASK64 = (1 << 64) - 1
_GOLDEN = 0x9E3779B97F4A7C15  # splitmix64 increment (2^64 / golden ratio)
_MIX1 = 0xBF58476D1CE4E5B9
_MIX2 = 0x94D049BB133111EB


# --------------------------------------------------------------------------
# offsets


def uniform_offsets(C: int, n: int) -> np.ndarray:
    """Tiling j displaced by j / C of a tile width along every input (Albus).

    Returns float64[C, n] with ``offsets[j, i] = j / C``.
    """
    j = np.arange(C, dtype=np.float64)[:, None]
    return np.repeat(j / C, n, axis=1)


def asymmetric_offsets(C: int, n: int) -> np.ndarray:
    """Sutton & Barto (2018) section 9.5.4 displacements (1, 3, 5, ...).

    Returns float64[C, n] with ``offsets[j, i] = ((j * (2 i + 1)) mod C) / C``
    (i 0-based), so the tilings are not all shifted along the diagonal.
    """
    j = np.arange(C, dtype=np.int64)[:, None]
    i = np.arange(n, dtype=np.int64)[None, :]
    return ((j * (2 * i + 1)) % C).astype(np.float64) / C


# --------------------------------------------------------------------------
# compiled kernel


@kernel
def _reduce(a, N):
    """a mod N for 0 <= a; divides only when a >= 2N (an int64 division is slow).

    Below 2N it is a compare and a select (no data-dependent branch).
    """
    if a >= 2 * N:
        return a % N
    return a - N if a >= N else a


@kernel
def clip_scalar(x, lo, hi):
    """``min(max(x, lo), hi)`` with Python's semantics (also for NaN), as two selects.

    numba's builtin ``min`` / ``max`` on floats cost about 25 ns each (they
    are generic reductions); this compiles to two compares.
    """
    if lo > x:  # max(x, lo) returns lo only if lo > x
        x = lo
    if hi < x:  # min(., hi) returns hi only if hi < .
        x = hi
    return x


@kernel
def _splitmix64(z):
    """splitmix64 finaliser on a uint64 (wrapping arithmetic)."""
    z = z + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@kernel
def _tile(u, offset, M):
    """a = floor(u + offset) clamped to 0..M (u + offset may be < 0 only for bad offsets)."""
    v = u + offset
    a = np.int64(v)  # truncation == floor for v >= 0; v < 0 clamps to 0 either way
    if a > M:
        return M
    if a < 0:
        return 0
    return a


@kernel
def cmac_address_constant(M, n, N, mode):
    """The N-dependent constant of an address mode, for :func:`cmac_cells_from_codes`.

    ``HASH_PAPER``: ``sum_{i=1..n} M^(i-1) mod N`` (the constant of eq. 15);
    ``HASH_MIXED_RADIX``: ``(M+1)^n mod N`` (the per-tiling factor);
    ``HASH_HASH``, ``HASH_NONE``: 0 (unused). Costs a few int64 divisions, so
    loops compute it once, outside the loop.
    """
    constant = 0
    power = 1 % N
    if mode == HASH_PAPER:
        for i in range(n):
            constant = _reduce(constant + power, N)
            power = (power * M) % N
    elif mode == HASH_MIXED_RADIX:
        for i in range(n):
            power = (power * (M + 1)) % N
        constant = power
    return constant


@kernel
def cmac_tile_codes(obs, low, high, offsets, M, mode, codes):
    """Per tiling j, the part of the address that does not depend on N, into ``codes`` (int64[C]).

    ``HASH_PAPER``: the tile sum ``sum_i a_j(i)``; ``HASH_HASH``: the chained
    splitmix64 hash of ``(j, a_j(1..n))`` (uint64 bits); ``HASH_NONE``: the
    exact address ``j (M+1)^n + sum_i a_j(i) (M+1)^(i-1)``. Not defined for
    ``HASH_MIXED_RADIX`` (its terms are reduced mod N as they are added).

    Inputs are the outer loop: ``u_i = (x_i - low_i) / w_i`` with
    ``w_i = (high_i - low_i) / M`` is computed once per input (the exact same
    floating-point expression as the reference, so the tiles are identical).
    """
    C = offsets.shape[0]
    n = obs.shape[0]
    for j in range(C):
        codes[j] = np.int64(_splitmix64(np.uint64(j))) if mode == HASH_HASH else 0
    power = 1  # (M+1)^(i-1), exact (HASH_NONE only)
    for i in range(n):
        x = clip_scalar(obs[i], low[i], high[i])
        w = (high[i] - low[i]) / M
        # a_j(i) = floor((x_i - low_i) / w_i + offset_ji), in 0..M
        u = (x - low[i]) / w
        if mode == HASH_PAPER:
            for j in range(C):
                codes[j] += _tile(u, offsets[j, i], M)
        elif mode == HASH_HASH:
            for j in range(C):
                h = np.uint64(codes[j]) ^ np.uint64(_tile(u, offsets[j, i], M))
                codes[j] = np.int64(_splitmix64(h))
        else:
            for j in range(C):
                codes[j] += _tile(u, offsets[j, i], M) * power
            power = power * (M + 1)
    if mode == HASH_NONE:
        for j in range(C):
            codes[j] += j * power  # here power == (M+1)^n


@kernel
def _hash_cells(codes, N, out):
    """``HASH_HASH``: ``out_j = code_j mod N`` on the uint64 bits; a mask ``& (N - 1)`` when N is a power of two.

    Both give the same cells (for unsigned h and N = 2^k, h mod N is its low
    k bits); the mask saves a 64-bit division per tiling.
    """
    C = codes.shape[0]
    n = np.uint64(N)
    if (n & (n - np.uint64(1))) == 0:
        mask = n - np.uint64(1)
        for j in range(C):
            out[j] = np.int64(np.uint64(codes[j]) & mask)
    else:
        for j in range(C):
            out[j] = np.int64(np.uint64(codes[j]) % n)


@kernel
def cmac_cells_from_codes(codes, N, mode, address_constant, out):
    """Active cells from the N-independent codes of :func:`cmac_tile_codes`.

    ``address_constant = cmac_address_constant(M, n, N, mode)``. ``out`` may be ``codes``.
    ``HASH_PAPER``: ``F_j = (code_j + address_constant) mod N`` (eq. 15-16);
    ``HASH_HASH``: ``F_j = code_j mod N`` (unsigned, :func:`_hash_cells`); ``HASH_NONE``: the code.
    """
    C = codes.shape[0]
    if mode == HASH_PAPER:
        for j in range(C):
            out[j] = _reduce(_reduce(codes[j], N) + address_constant, N)
    elif mode == HASH_HASH:
        _hash_cells(codes, N, out)
    else:
        for j in range(C):
            out[j] = codes[j]


@kernel
def _mixed_radix_cells(obs, low, high, offsets, M, N, out):
    """``HASH_MIXED_RADIX``: ``A_j = sum_i a_j(i) (M+1)^(i-1) + j (M+1)^n mod N``, reduced term by term."""
    C = offsets.shape[0]
    n = obs.shape[0]
    for j in range(C):
        out[j] = 0
    power = 1 % N  # (M+1)^(i-1) mod N
    for i in range(n):
        x = clip_scalar(obs[i], low[i], high[i])
        w = (high[i] - low[i]) / M
        u = (x - low[i]) / w
        for j in range(C):
            out[j] = _reduce(out[j] + _tile(u, offsets[j, i], M) * power, N)
        power = _reduce(power * (M + 1), N)
    for j in range(C):
        # per-tiling term j (M+1)^n, then mod N (here power == (M+1)^n mod N)
        out[j] = (out[j] + (j % N) * power) % N


@kernel(inline=False)
def _mixed_radix_cells_call(obs, low, high, offsets, M, N, out):
    """``_mixed_radix_cells`` as a call: the shared-tiles kernel falls back to it
    (not inlined, to keep the compile time of the loops that inline the pair down)."""
    _mixed_radix_cells(obs, low, high, offsets, M, N, out)


@kernel
def cmac_active_cells(obs, low, high, offsets, M, N, mode, out):
    """Write the C active cell indices of ``obs`` into ``out`` (int64[C]).

    obs, low, high: float64[n] (obs finite; clipped to [low, high]);
    offsets: float64[C, n] in tile widths, in [0, 1); M: partitions per input;
    N: number of physical cells (N (M+1) < 2^63); mode: one of the
    ``HASH_*`` constants. Does not allocate.
    """
    if mode == HASH_MIXED_RADIX:
        _mixed_radix_cells(obs, low, high, offsets, M, N, out)
        return
    cmac_tile_codes(obs, low, high, offsets, M, mode, out)
    cmac_cells_from_codes(out, N, mode, cmac_address_constant(M, obs.shape[0], N, mode), out)


@kernel
def cmac_active_cells_pair(obs, low, high, offsets, M, N_a, N_c, mode, addr_const_a, addr_const_c, out_a, out_c):
    """The active cells of two CMACs that differ only in N (the actor's and the critic's).

    Same as ``cmac_active_cells(obs, low, high, offsets, M, N_a, mode, out_a)``
    and the same with ``N_c`` into ``out_c``, but the tiles are computed once:
    the tile codes do not depend on N (:func:`cmac_tile_codes`).
    ``addr_const_a = cmac_address_constant(M, n, N_a, mode)``, likewise ``addr_const_c`` (pass
    them precomputed: they cost int64 divisions).
    """
    if mode == HASH_MIXED_RADIX:
        _mixed_radix_cells_call(obs, low, high, offsets, M, N_a, out_a)
        _mixed_radix_cells_call(obs, low, high, offsets, M, N_c, out_c)
        return
    cmac_tile_codes(obs, low, high, offsets, M, mode, out_c)
    # cmac_cells_from_codes for both N in one loop
    if mode == HASH_PAPER:
        for j in range(out_c.shape[0]):
            code = out_c[j]
            out_a[j] = _reduce(_reduce(code, N_a) + addr_const_a, N_a)
            out_c[j] = _reduce(_reduce(code, N_c) + addr_const_c, N_c)
    elif mode == HASH_HASH:
        _hash_cells(out_c, N_a, out_a)  # out_a first: out_c still holds the codes
        _hash_cells(out_c, N_c, out_c)
    else:
        for j in range(out_c.shape[0]):
            out_a[j] = out_c[j]


# --------------------------------------------------------------------------
# readable reference


def _splitmix64_reference(z: int) -> int:
    z = (z + _GOLDEN) & _MASK64
    z = ((z ^ (z >> 30)) * _MIX1) & _MASK64
    z = ((z ^ (z >> 27)) * _MIX2) & _MASK64
    return z ^ (z >> 31)


def tile_indices_reference(obs, low, high, offsets, M) -> np.ndarray:
    """Tile indices a_j(i) as int64[C, n], each in 0..M."""
    x = np.clip(obs, low, high)
    w = (high - low) / M
    a = np.floor((x - low) / w + offsets).astype(np.int64)
    return np.clip(a, 0, M)


def cmac_active_cells_reference(obs, low, high, offsets, M, N, mode, out) -> None:
    """Readable twin of ``cmac_active_cells`` (exact Python-int arithmetic)."""
    tiles = tile_indices_reference(obs, low, high, offsets, M)
    n = tiles.shape[1]
    for j, a in enumerate(tiles.tolist()):
        if mode == HASH_PAPER:
            address = sum(a[i] + M**i for i in range(n)) % N
        elif mode == HASH_MIXED_RADIX:
            address = (sum(a[i] * (M + 1) ** i for i in range(n)) + j * (M + 1) ** n) % N
        elif mode == HASH_HASH:
            h = _splitmix64_reference(j)
            for ai in a:
                h = _splitmix64_reference(h ^ ai)
            address = h % N
        elif mode == HASH_NONE:
            address = j * (M + 1) ** n + sum(a[i] * (M + 1) ** i for i in range(n))
        else:
            raise ValueError(f"unknown mode {mode}")
        out[j] = address


def cmac_active_cells_pair_reference(obs, low, high, offsets, M, N_a, N_c, mode, addr_const_a, addr_const_c,
                                     out_a, out_c) -> None:
    """Readable twin of ``cmac_active_cells_pair``: two independent CMACs (addr_const_a, addr_const_c unused)."""
    cmac_active_cells_reference(obs, low, high, offsets, M, N_a, mode, out_a)
    cmac_active_cells_reference(obs, low, high, offsets, M, N_c, mode, out_c)


# --------------------------------------------------------------------------
# validated class


def _bound_array(name: str, value) -> np.ndarray:
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be a 1-D array of finite floats, got {value!r}") from error
    if array.ndim != 1 or array.size == 0 or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be a non-empty 1-D array of finite floats, got {value!r}")
    array.flags.writeable = False
    return array


class CMAC:
    """CMAC tile coder over the box ``[low, high]`` (paper eq. 14-17).

    Args:
        low: lower input bounds, float64[n] (inputs below are clipped).
        high: upper input bounds, float64[n], ``low < high`` elementwise.
        M: partitions per input (tile indices 0..M).
        C: number of tilings.
        N: number of physical memory cells; for ``hashing="none"`` leave it
            ``None`` (it is ``C (M+1)^n``; any other value is an error).
        hashing: address mode, one of ``"paper"``, ``"mixed_radix"``,
            ``"hash"``, ``"none"`` (see the module docstring).
        tilings: ``"uniform"`` (offset j / C) or ``"asymmetric"``
            (Sutton & Barto 9.5.4).

    The arrays ``low``, ``high`` and ``offsets`` are read-only float64.
    """

    __slots__ = ("_low", "_high", "_M", "_C", "_N", "_hashing", "_tilings", "_offsets")

    def __init__(self, low, high, M: int, C: int, N: int | None = None,
                 hashing: str = "paper", tilings: str = "uniform") -> None:
        low = _bound_array("low", low)
        high = _bound_array("high", high)
        if high.shape != low.shape:
            raise ValueError(f"high must have the shape of low {low.shape}, got {high.shape}")
        if not np.all(low < high):
            raise ValueError(f"low must be < high elementwise, got low={low}, high={high}")
        # the caps of kac_gym.agents.limits keep every address below 2^45 (no int64 overflow)
        M = check_int("M", M, maximum=MAX_PARTITIONS)
        C = check_int("C", C, maximum=MAX_TILINGS)
        if hashing not in HASHING_MODES:
            raise ValueError(f"hashing must be one of {sorted(HASHING_MODES)}, got {hashing!r}")
        if tilings not in TILINGS:
            raise ValueError(f"tilings must be one of {list(TILINGS)}, got {tilings!r}")
        n = check_int("low (its length n)", low.shape[0], maximum=MAX_OBS_DIM)
        if hashing == "none":
            cells = unhashed_cells(C, M, n)
            if N is not None and (check_int("N", N) != cells):
                raise ValueError(f"N must be None or C (M+1)^n = {cells} with hashing='none', got {N!r}")
            N = cells
        else:
            if N is None:
                raise ValueError(f"N must be a positive int with hashing={hashing!r}, got None")
            N = check_int("N", N, maximum=MAX_CELLS)
        offsets = uniform_offsets(C, n) if tilings == "uniform" else asymmetric_offsets(C, n)
        offsets.flags.writeable = False
        self._low, self._high, self._M, self._C, self._N = low, high, M, C, N
        self._hashing, self._tilings, self._offsets = hashing, tilings, offsets

    low = property(lambda self: self._low, doc="lower input bounds, float64[n]")
    high = property(lambda self: self._high, doc="upper input bounds, float64[n]")
    M = property(lambda self: self._M, doc="partitions per input")
    C = property(lambda self: self._C, doc="number of tilings")
    N = property(lambda self: self._N, doc="number of physical memory cells")
    hashing = property(lambda self: self._hashing, doc="address mode name")
    tilings = property(lambda self: self._tilings, doc="tiling displacement name")

    @property
    def n(self) -> int:
        """Number of inputs."""
        return self._low.shape[0]

    @property
    def offsets(self) -> np.ndarray:
        """Tiling displacements, float64[C, n] in tile widths (read-only)."""
        return self._offsets

    @property
    def mode(self) -> int:
        """The ``HASH_*`` constant passed to the kernel."""
        return HASHING_MODES[self._hashing]

    @property
    def num_cells(self) -> int:
        """Length of a weight vector over these features (= N)."""
        return self._N

    def active_cells(self, obs) -> np.ndarray:
        """The C active cell indices of one observation, int64[C]."""
        x = np.asarray(obs, dtype=np.float64)
        if x.shape != self._low.shape:
            raise ValueError(f"obs must have shape {self._low.shape}, got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError(f"obs must be finite, got {x}")
        out = np.empty(self._C, dtype=np.int64)
        cmac_active_cells(np.ascontiguousarray(x), self._low, self._high, self._offsets,
                          self._M, self._N, self.mode, out)
        return out

    def __repr__(self) -> str:
        return (f"CMAC(low={self._low.tolist()}, high={self._high.tolist()}, M={self._M}, "
                f"C={self._C}, N={self._N}, hashing={self._hashing!r}, tilings={self._tilings!r})")

