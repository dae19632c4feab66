"""KAC's covariance update (9) on the cart-pole's padded 30 x 32 P: the kernel against triangle-and-mirror variants.

P is bit-symmetric, so updating one triangle and mirroring it gives the same
P bit for bit; this times whether it is faster. Each variant is checked to
give the kernel's P exactly (the lower bound, "triangle only", leaves the
lower triangle stale and is not a valid update), then timed on the same P,
CPU time, interleaved over ``--rounds`` rounds, each of ``--calls`` calls.

    python benchmarks/experiments/covariance_update_variants.py --rounds 5
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numba
import numpy as np

from kac_gym.agents.kernels.kalman_critic import kalman_covariance_update
from kac_gym.agents.loops.fused_loop import aligned_zeros

OPTIONS = {"_nrt": False, "error_model": "numpy", "forceinline": True}


@numba.njit(**OPTIONS)
def _gain(Ph, denom, gain):
    scale = 1.0 / math.sqrt(denom)
    for i in range(gain.shape[0]):
        gain[i] = Ph[i] * scale


@numba.njit(**OPTIONS)
def triangle_rows_mirror(P, Ph, denom, q, gain):
    """Row i from column 4 floor(i / 4) on (aligned vectors), then its columns left of that copied from above."""
    N, L = P.shape
    _gain(Ph, denom, gain)
    for i in range(N):
        gi = gain[i]
        j0 = i & ~3
        for j in range(j0, L):
            P[i, j] -= gi * gain[j]
        for j in range(j0):
            P[i, j] = P[j, i]


@numba.njit(**OPTIONS)
def triangle_column_mirror(P, Ph, denom, q, gain):
    """The upper triangle by rows, each new entry also stored to its mirror (a column store)."""
    N, L = P.shape
    _gain(Ph, denom, gain)
    for i in range(N):
        gi = gain[i]
        P[i, i] -= gi * gain[i]
        for j in range(i + 1, N):
            x = P[i, j] - gi * gain[j]
            P[i, j] = x
            P[j, i] = x


@numba.njit(**OPTIONS)
def triangle_only(P, Ph, denom, q, gain):
    """Only the upper triangle in blocks of 4 (not a valid update: a lower bound of any triangle scheme)."""
    N, L = P.shape
    _gain(Ph, denom, gain)
    for i in range(N):
        gi = gain[i]
        j = i & ~3
        while j < L:
            P[i, j] -= gi * gain[j]
            P[i, j + 1] -= gi * gain[j + 1]
            P[i, j + 2] -= gi * gain[j + 2]
            P[i, j + 3] -= gi * gain[j + 3]
            j += 4


VARIANTS = {"kernel (all rows)": kalman_covariance_update, "triangle, row mirror": triangle_rows_mirror,
            "triangle, column mirror": triangle_column_mirror, "triangle only (invalid)": triangle_only}


def _timer(update):
    @numba.njit(_nrt=False, error_model="numpy")
    def calls(P, Ph, gain, n):
        for _ in range(n):
            update(P, Ph, 1.0, 0.0, gain)
        return P[0, 0]
    return calls


def _arrays():
    """A symmetric positive definite 30 x 30 P in an aligned 30 x 32 buffer, a small P h (P stays far from 0)."""
    rng = np.random.default_rng(0)
    A = rng.normal(size=(30, 30))
    P = aligned_zeros(30, 32)
    P[:, :30] = A @ A.T + 30.0 * np.eye(30)
    Ph = aligned_zeros(1, 64)[0]
    Ph[:30] = rng.normal(size=30) * 1e-4
    return P, Ph, aligned_zeros(1, 64)[0]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--calls", type=int, default=2_000_000)
    args = parser.parse_args()
    expected, Ph, gain = _arrays()
    kalman_covariance_update(expected, Ph, 1.3, 0.0, gain)
    timers = {}
    for name, update in VARIANTS.items():
        P, Ph, gain = _arrays()
        update(P, Ph, 1.3, 0.0, gain)
        print(f"{name:26s} same P as the kernel: {np.array_equal(P, expected)}")
        timers[name] = _timer(update)
        timers[name](P, Ph, gain, 10)
    ns = {name: [] for name in VARIANTS}
    for _ in range(args.rounds):
        for name, calls in timers.items():
            P, Ph, gain = _arrays()
            start = time.process_time()
            calls(P, Ph, gain, args.calls)
            ns[name].append((time.process_time() - start) / args.calls * 1e9)
    base = min(ns["kernel (all rows)"])
    for name, x in ns.items():
        print(f"{name:26s} ns per update: best {min(x):7.1f}  median {statistics.median(x):7.1f}  "
              f"time of the best vs the kernel {min(x) / base:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
