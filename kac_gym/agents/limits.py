"""The documented ranges of the agents' sizes, checked where values enter.

Every size that decides an index or an allocation has a range, checked
before anything is allocated (constructor, ``load``, ``learn_trials``, the
benchmark CLI and sweeps all go through these functions). A value outside
raises ``ValueError`` naming the cap.

The ranges are chosen so that

- no CMAC address can overflow int64: the largest intermediate of the
  kernels (:mod:`kac_gym.agents.kernels.cmac`) is ``N * (M + 1)`` or
  ``n * M + N``, below ``2^45`` at the caps, so every active cell is in
  ``[0, N)`` for every accepted input (``tests/test_limits.py`` fuzzes the
  address modes at the bounds);
- no single array exceeds ``MAX_ARRAY_BYTES`` (512 MiB): a weight vector of
  ``MAX_CELLS`` float64 is 128 MiB (the kernels' scratch 256 MiB), a full
  covariance of ``MAX_FULL_COVARIANCE_CELLS`` cells is 512 MiB, a trajectory
  buffer of ``MAX_STEPS`` steps of 4 variables is 128 MiB.

=========================  ==============================  ===================
value                      range                           why
=========================  ==============================  ===================
n_tilings (C)              1 .. 1024                       cells per step
n_partitions (M)           1 .. 2^20                       address arithmetic
actor_cells, critic_cells  1 .. 2^24 (also C (M+1)^n       weight vectors
                           with ``hashing="none"``)
critic_cells, full P       1 .. 8192 (KAC full, Fast-AHC)  N x N covariance
observation dimensions     1 .. 1024                       tiling offsets
action dimensions (D)      1 .. 64, D x actor_cells        actor weight rows
                           <= 2^26
Discrete(n) actions        2 .. 64, n x actor_cells        actor weight rows
                           <= 2^26
max_trials                 1 .. 10^7                       per-trial arrays
max_steps                  1 .. 2^22                       trajectory buffers
total_timesteps            0 .. 10^15                      int64 step counter
=========================  ==============================  ===================
"""

from __future__ import annotations

import math
import numbers

MAX_ARRAY_BYTES = 2**29
MAX_TILINGS = 1024
MAX_PARTITIONS = 2**20
MAX_CELLS = 2**24
MAX_FULL_COVARIANCE_CELLS = 8192
MAX_OBS_DIM = 1024
MAX_ACTION_DIM = 64
MIN_DISCRETE_ACTIONS = 2
MAX_DISCRETE_ACTIONS = 64
MAX_TRIALS = 10**7
MAX_STEPS = 2**22
MAX_TIMESTEPS = 10**15


def check_int(name: str, value, minimum: int = 1, maximum: int | None = None) -> int:
    """``value`` as an int in ``[minimum, maximum]``; bools, floats and strings are refused."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be <= {maximum} (the documented cap, see "
                         f"kac_gym.agents.limits), got {value!r}")
    return int(value)


def check_timesteps(name: str, value) -> int:
    """A step count >= 0: an integer, or an integral float as SB3 users write it (``1e5``)."""
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, numbers.Integral)):
        if not (math.isfinite(value) and float(value).is_integer()):
            raise ValueError(f"{name} must be a whole number of steps, got {value!r}")
        value = int(value)
    return check_int(name, value, minimum=0, maximum=MAX_TIMESTEPS)


def check_actor_rows(D: int, N_a: int, rows: str = "action dimensions") -> None:
    """A D x N_a actor needs ``D N_a`` float64 within ``MAX_ARRAY_BYTES``, or ValueError (``rows``: what D counts)."""
    if 8 * D * N_a > MAX_ARRAY_BYTES:
        raise ValueError(f"{D} {rows} x actor_cells={N_a} is a {D} x {N_a} actor "
                         f"({8 * D * N_a / 2**20:.0f} MiB), more than the cap of {MAX_ARRAY_BYTES // 2**20} MiB "
                         f"(kac_gym.agents.limits.MAX_ARRAY_BYTES); use fewer actor_cells")


def unhashed_cells(C: int, M: int, n: int) -> int:
    """Cells of a CMAC without hashing, ``C (M+1)^n``, or ValueError above ``MAX_CELLS``.

    Computed with Python ints, so a huge value is reported, never wrapped.
    """
    cells = C * (M + 1) ** n
    if cells > MAX_CELLS:
        raise ValueError(f"hashing='none' needs C (M+1)^n = {C} x {M + 1}^{n} cells, more than "
                         f"the cap {MAX_CELLS} (kac_gym.agents.limits.MAX_CELLS); use a hashed "
                         f"address mode or fewer partitions / tilings")
    return cells


def check_full_covariance_cells(N: int) -> int:
    """A full N x N covariance needs ``N <= MAX_FULL_COVARIANCE_CELLS`` (512 MiB of float64)."""
    if N > MAX_FULL_COVARIANCE_CELLS:
        raise ValueError(
            f"critic_cells={N} needs an {N} x {N} covariance ({8 * N * N / 2**30:.1f} GiB), more "
            f"than the cap of {MAX_FULL_COVARIANCE_CELLS} cells "
            f"(kac_gym.agents.limits.MAX_FULL_COVARIANCE_CELLS); use KACAgent(covariance='diagonal'), "
            f"ACAgent or a hashed CMAC with fewer cells")
    return N
