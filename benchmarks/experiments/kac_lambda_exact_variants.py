"""KAC(lambda)'s diagonal step on the acrobot preset: the kernel against an exact single pass, and S alone.

The kernel (``diagonal_kalman_lambda_td_update``) makes two passes over the
trace's support bit set a step: decay and S = 1 + sum_i p_i e_i^2, then the
update of v and diag(P). The single pass here defers step t's update of
each cell into step t+1's pass (update, decay and S together; the active
cells are updated before delta and after S, so delta, act's V(s) and every
result are the kernel's bit for bit, checked below). "S alone" is the sum
of a step's ~1,060 terms in ascending order, one addition at a time: the
order that keeps the committed runs bit for bit, a floor of any exact step.

The steps are a recorded run of the preset's CMAC cells (100 trials of 300
steps, actions of an untrained agent); CPU time, interleaved rounds.

    python benchmarks/experiments/kac_lambda_exact_variants.py --rounds 5
"""

from __future__ import annotations

import argparse
import statistics
import time

import numba
import numpy as np
from numba.cpython.unsafe.numbers import trailing_zeros

from kac_gym.agents.kernels.kalman_critic import diagonal_kalman_entry
from kac_gym.agents.kernels.kalman_lambda_critic import diagonal_kalman_lambda_td_update
from kac_gym.agents.kernels.td_error import td_error
from kac_gym.agents.kernels.traces import TRACE_FLOOR

#: numba options of the kernels (kac_gym.jit's, no disk cache)
opts = {"_nrt": False, "error_model": "numpy", "forceinline": True}


@numba.njit(**opts)
def defer_step(v, p, e, support, pend, idx, idx_next, reward, gamma, lam, q, terminal):
    """One step, the last step's update deferred into this step's pass (q = 0 only).

    ``support``: int64[3 W], the support bits, the cells touched in this step
    (zero between steps) and the cells already updated with the last S;
    ``pend``: (has a pending update, its delta / S, its 1 / S).
    """
    decay = gamma * lam
    W = support.shape[0] // 3
    has = pend[0] != 0.0
    pstep = pend[1]
    pinv = pend[2]
    use_next = not terminal
    n_act = idx.shape[0] + (idx_next.shape[0] if use_next else 0)
    C = idx.shape[0]
    # before: the pending update and the decay of each active cell, once
    for k in range(n_act):
        c = idx[k] if k < C else idx_next[k - C]
        w = c >> 6
        b = np.int64(1) << (c & 63)
        if (support[W + w] & b) == 0:
            support[W + w] |= b
            if (support[w] & b) != 0:
                ec = e[c]
                if has and (support[2 * W + w] & b) == 0 and ec != 0.0:
                    diagonal_kalman_entry(v, p, c, ec, pstep, pinv)
                x = ec * decay
                e[c] = x if abs(x) >= TRACE_FLOOR else 0.0
    delta = td_error(v, idx, idx_next, reward, gamma, terminal)
    for k in range(C):
        c = idx[k]
        e[c] += 1.0
        support[c >> 6] |= np.int64(1) << (c & 63)
    if use_next:
        for k in range(idx_next.shape[0]):
            c = idx_next[k]
            e[c] -= gamma
            support[c >> 6] |= np.int64(1) << (c & 63)
    # one pass: the pending update, the decay, S
    total = 1.0
    for wi in range(W):
        word = support[wi]
        touched = support[W + wi]
        done = support[2 * W + wi] if has else np.int64(-1)
        support[W + wi] = 0
        support[2 * W + wi] = 0
        while word != 0:
            low = word & -word
            i = wi * 64 + trailing_zeros(word)
            word ^= low
            if (touched & low) == 0:
                ei = e[i]
                if (done & low) == 0 and ei != 0.0:
                    diagonal_kalman_entry(v, p, i, ei, pstep, pinv)
                x = ei * decay
                x = x if abs(x) >= TRACE_FLOOR else 0.0
                e[i] = x
                if x == 0.0:
                    support[wi] ^= low
                    continue
            ei = e[i]
            if ei != 0.0:
                total += p[i] * ei * ei
    step = delta / total
    inv = 1.0 / total
    # after: the active cells' update now (V(s') is read by the next act and td_error)
    for k in range(n_act):
        c = idx[k] if k < C else idx_next[k - C]
        w = c >> 6
        b = np.int64(1) << (c & 63)
        if (support[2 * W + w] & b) == 0:
            support[2 * W + w] |= b
            ec = e[c]
            if ec != 0.0:
                diagonal_kalman_entry(v, p, c, ec, step, inv)
    pend[0] = 1.0
    pend[1] = step
    pend[2] = inv
    return delta

@numba.njit(**opts)
def defer_flush(v, p, e, support, pend):
    """Apply the pending update to the cells not yet updated (before the trace is reset, or read)."""
    W = support.shape[0] // 3
    if pend[0] != 0.0:
        for wi in range(W):
            word = support[wi]
            done = support[2 * W + wi]
            while word != 0:
                low = word & -word
                i = wi * 64 + trailing_zeros(word)
                word ^= low
                if (done & low) == 0 and e[i] != 0.0:
                    diagonal_kalman_entry(v, p, i, e[i], pend[1], pend[2])
    for wi in range(W, 3 * W):
        support[wi] = 0
    pend[0] = 0.0


@numba.njit(_nrt=False, error_model="numpy")
def run_kernel(v, p, e, support, pend, idx, idx_next, reward, terminal, start, gamma, lam):
    acc = 0.0
    for t in range(idx.shape[0]):
        if start[t]:
            e[:] = 0.0
            support[:] = 0
        acc += diagonal_kalman_lambda_td_update(v, p, e, support, idx[t], idx_next[t], reward[t], gamma, lam, 0.0,
                                                terminal[t])
    return acc


@numba.njit(_nrt=False, error_model="numpy")
def run_deferred(v, p, e, support, pend, idx, idx_next, reward, terminal, start, gamma, lam):
    acc = 0.0
    for t in range(idx.shape[0]):
        if start[t]:
            defer_flush(v, p, e, support, pend)
            e[:] = 0.0
            support[:] = 0
        acc += defer_step(v, p, e, support, pend, idx[t], idx_next[t], reward[t], gamma, lam, 0.0, terminal[t])
    defer_flush(v, p, e, support, pend)
    return acc


@numba.njit(_nrt=False, error_model="numpy")
def run_s_alone(p, e, cells, steps):
    """``steps`` times S = 1 + sum_i p_i e_i^2 over ``cells`` (ascending), one addition at a time."""
    acc = 0.0
    for _ in range(steps):
        total = 1.0
        for k in range(cells.shape[0]):
            i = cells[k]
            total += p[i] * e[i] * e[i]
        acc += total
    return acc


def record(steps: int):
    """The preset's cells of (s, s'), rewards, terminals and trial starts along ``steps`` env steps."""
    import gymnasium as gym

    import kac_gym  # noqa: F401
    from kac_gym import KACAgent

    env = gym.make("KACAcrobot-v0", max_episode_steps=300)
    agent = KACAgent(env, seed=0)
    cmac = agent.critic_cmac
    rows, rows_next, rewards, terminals, starts = [], [], [], [], []
    obs, _ = env.reset(seed=0)
    new = True
    for _ in range(steps):
        action, _ = agent.predict(obs, deterministic=False)
        obs2, r, terminated, truncated, _ = env.step(action)
        rows.append(cmac.active_cells(obs))
        rows_next.append(cmac.active_cells(obs2))
        rewards.append(r)
        terminals.append(terminated)
        starts.append(new)
        new = terminated or truncated
        obs = env.reset()[0] if new else obs2
    return (np.array(rows), np.array(rows_next), np.array(rewards, dtype=np.float64), np.array(terminals),
            np.array(starts), cmac.N, agent.hyperparameters["gamma"], agent.hyperparameters["lam"])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=30_000)
    args = parser.parse_args()
    idx, idx_next, reward, terminal, start, N, gamma, lam = record(args.steps)
    W = (N + 63) // 64

    def fresh(words):
        return np.zeros(N), np.ones(N), np.zeros(N), np.zeros(words * W, dtype=np.int64), np.zeros(3)

    seq = (idx, idx_next, reward, terminal, start, gamma, lam)
    a = fresh(2)
    b = fresh(3)
    same = run_kernel(*a, *seq) == run_deferred(*b, *seq)
    print("deferred single pass == kernel, bit for bit (delta sum, v, diag(P), trace):",
          bool(same and all(np.array_equal(x, y) for x, y in zip(a[:3], b[:3]))))
    cells = np.sort(np.random.default_rng(0).choice(N, 1060, replace=False))
    runs = {"kernel (two passes)": lambda: run_kernel(*fresh(2), *seq),
            "deferred single pass": lambda: run_deferred(*fresh(3), *seq),
            "S alone (1,060 terms)": lambda: run_s_alone(np.ones(N), np.ones(N), cells, idx.shape[0])}
    ns = {name: [] for name in runs}
    for _ in range(args.rounds):
        for name, run in runs.items():
            t = time.process_time()
            run()
            ns[name].append((time.process_time() - t) / idx.shape[0] * 1e9)
    for name, x in ns.items():
        print(f"{name:24s} ns per step: best {min(x):6.0f}  median {statistics.median(x):6.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
