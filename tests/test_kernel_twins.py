"""Every agent kernel against its readable NumPy twin: one parametrized test, random inputs.

A case builds the arguments from a seeded Generator; the kernel and its
twin run on separate copies, and their return values and every array they
changed must agree (exactly, or to ``rtol`` where a kernel reorders the
arithmetic: the Kalman kernels multiply by 1 / S instead of dividing).
``test_every_public_kernel_has_a_twin_case`` fails when a kernel is added
without a twin and a case here.
"""

import copy
import inspect

import numpy as np
import pytest

from kac_gym.agents.kernels import (actor, cmac, fixed_point_kalman_critic, kalman_critic, kalman_lambda_critic,
                                    residual_td_critic, rls_td_critic, softmax_actor, sparse_dphi, td_critic, td_error,
                                    traces)

N, C = 24, 4
KERNEL_MODULES = [actor, cmac, fixed_point_kalman_critic, kalman_critic, kalman_lambda_critic, residual_td_critic,
                  rls_td_critic, softmax_actor, sparse_dphi, td_critic, td_error, traces]
#: kernels that are pieces of another kernel's equation (tested through it) or plain arithmetic
HELPERS = {"clip_scalar", "env_action", "cmac_address_constant", "cmac_tile_codes", "cmac_cells_from_codes",
           "diagonal_kalman_entry", "clear_support"}
#: scratch arguments, whose contents after a call are not part of the result
SCRATCH = {"work", "gain"}


def _spd(rng, n):
    a = rng.standard_normal((n, n))
    return a @ a.T / n + 0.5 * np.eye(n)


def _transition(rng, n=N):
    idx = rng.integers(0, n, C)
    idx[1] = idx[0]  # a repeated cell counts twice
    return idx, rng.integers(0, n, C), float(rng.standard_normal()), bool(rng.random() < 0.3)


def _trace(rng, n=N):
    e = rng.standard_normal(n)
    e[:3] = [1e-25, 0.0, -1e-19]  # below, at and above the floor after decay
    return e


def case_dphi_rows(rng):
    idx, nxt, _, term = _transition(rng)
    return (rng.standard_normal((N, N + 8)), idx, nxt, 0.9, term, np.zeros(N + 8)), 1e-13


def case_dphi_dot(rng):
    idx, nxt, _, term = _transition(rng)
    return (rng.standard_normal(N), idx, nxt, 0.9, term), 1e-13


def case_td_error(rng):
    idx, nxt, r, term = _transition(rng)
    return (rng.standard_normal(N), idx, nxt, r, 0.9, term), 0.0


def case_scaled_td_error(rng):
    return (float(rng.standard_normal() * 5), np.array([rng.random(), float(rng.integers(0, 5))]),
            float(rng.choice([0.0, 1e-3, 0.5]))), 0.0


def case_decay_trace(rng):
    return (_trace(rng), 0.9 * 0.8), 0.0


def case_phi_trace_step(rng):
    return (_trace(rng), _transition(rng)[0], 0.9, 0.8), 0.0


def case_dphi_trace_step(rng):
    idx, nxt, _, term = _transition(rng)
    return (_trace(rng), idx, nxt, 0.9, 0.8, term), 0.0


def case_linear_output(rng):
    return (rng.standard_normal(N), _transition(rng)[0]), 1e-15


def case_exploration_sigma(rng):
    return (float(rng.standard_normal() * 100), 0.4, float(rng.choice([-2.0, 0.0, 0.5]))), 1e-15


def case_act(rng):
    idx_a, idx_c = _transition(rng)[:2]
    return (rng.standard_normal(N), rng.standard_normal(N), idx_a, idx_c, 0.4, 0.5, bool(rng.random() < 0.5),
            bool(rng.random() < 0.5), -0.5, 0.5, float(rng.standard_normal())), 1e-15


def case_actor_update(rng):
    return (rng.standard_normal(N), _transition(rng)[0], float(rng.standard_normal()), float(rng.standard_normal()),
            float(rng.standard_normal()), 0.3, 0.5, bool(rng.random() < 0.5), -0.5, 0.5), 0.0


def _discrete_n(rng):
    return int(rng.choice([2, 3, 7, 64]))


def case_softmax_policy(rng):
    n = _discrete_n(rng)
    w = rng.standard_normal((n, N)) * float(rng.choice([0.1, 3.0, 300.0]))
    if rng.random() < 0.3:
        w[n - 1] = w[0]  # a tie: the lowest index wins
    return (w, _transition(rng)[0], float(rng.choice([0.05, 1.0, 4.0])), np.zeros(n), np.zeros(n)), 1e-14


def _probs(rng):
    p = rng.random(_discrete_n(rng)) * (rng.random(1) < 0.8)  # some actions of probability 0
    p[rng.integers(p.size)] += 0.1
    return p / p.sum()


def case_sample_action(rng):
    return (_probs(rng), float(rng.choice([rng.random(), 0.0, 1.0 - 2**-53]))), 0.0


def case_policy_entropy(rng):
    return (_probs(rng),), 1e-14


def case_softmax_actor_update(rng):
    p = _probs(rng)
    return (rng.standard_normal((p.size, N)), _transition(rng)[0], float(rng.standard_normal()), p,
            int(rng.integers(p.size)), 0.3), 0.0


def case_kalman_td_update(rng):
    idx, nxt, r, term = _transition(rng)
    return (rng.standard_normal(N), _spd(rng, N), idx, nxt, r, 0.9, term, np.zeros(2 * N)), 1e-12


def case_diagonal_kalman_td_update(rng):
    idx, nxt, r, term = _transition(rng)
    return (rng.standard_normal(N), rng.random(N) + 0.1, idx, nxt, r, 0.9, term), 1e-12


def case_symmetric_kalman_update(rng):
    P = _spd(rng, N)
    h = rng.standard_normal(N)
    return (rng.standard_normal(N), P, P @ h, float(h @ P @ h), float(rng.standard_normal()), 1e-3,
            np.zeros(N)), 1e-12


def case_kalman_covariance_update(rng):
    P = _spd(rng, N)
    h = rng.standard_normal(N)
    return (P, P @ h, 1.0 + float(h @ P @ h), float(rng.choice([0.0, 1e-3])), np.zeros(N)), 1e-12


def case_kalman_lambda_td_update(rng):
    idx, nxt, r, term = _transition(rng)
    return (rng.standard_normal(N), _spd(rng, N), _trace(rng), idx, nxt, r, 0.9, float(rng.choice([0.0, 0.8])), 1e-3, term,
            np.zeros(2 * N)), 1e-12


def _sparse_trace(rng):
    e = np.where(rng.random(N) < 0.4, rng.standard_normal(N), 0.0)
    e[np.flatnonzero(e)[:1]] = 1e-25  # flushed by the next decay
    return e, traces.trace_support(e)


def case_diagonal_kalman_lambda_td_update(rng):
    idx, nxt, r, term = _transition(rng)
    e, support = _sparse_trace(rng)
    return (rng.standard_normal(N), rng.random(N) + 0.1, e, support, idx, nxt, r, 0.9, float(rng.choice([0.0, 0.8])),
            float(rng.choice([0.0, 1e-3])), term), 1e-12


def case_fixed_point_kalman_update(rng):
    idx, nxt, r, term = _transition(rng)
    lam = float(rng.choice([0.0, 0.8]))
    P = np.zeros((N, N + 8))  # rows padded, as in the fused loop
    P[:, :N] = _spd(rng, N)
    return (rng.standard_normal(N), P, _trace(rng), idx, nxt, r, 0.9, lam, float(rng.choice([0.0, 1e-3])), term,
            np.zeros(2 * (N + 8))), 1e-12


def case_diagonal_fixed_point_kalman_update(rng):
    idx, nxt, r, term = _transition(rng)
    e, support = _sparse_trace(rng)
    return (rng.standard_normal(N), rng.random(N) + 0.1, e, support, idx, nxt, r, 0.9, float(rng.choice([0.0, 0.8])),
            float(rng.choice([0.0, 1e-3])), term, np.zeros(2 * N)), 1e-12


def case_sparse_dphi_trace_step(rng):
    idx, nxt, _, term = _transition(rng)
    e, support = _sparse_trace(rng)
    return (e, support, idx, nxt, 0.9, 0.8, term, rng.random(N) + 0.1, 1.0), 0.0


def case_rls_td_update(rng):
    idx, nxt, r, term = _transition(rng)
    return (rng.standard_normal(N), _spd(rng, N), _trace(rng), idx, nxt, r, 0.9, float(rng.choice([0.0, 0.8])), term,
            np.zeros(2 * N)), 1e-11


def case_td_lambda_update(rng):
    idx, nxt, r, term = _transition(rng)
    return (rng.standard_normal(N), _trace(rng), idx, nxt, r, 0.9, float(rng.choice([0.0, 0.8])), 0.1, term), 1e-15


def case_residual_td_lambda_update(rng):
    idx, nxt, r, term = _transition(rng)
    return (rng.standard_normal(N), _trace(rng), idx, nxt, r, 0.9, float(rng.choice([0.0, 0.8])), 0.1, term), 1e-15


def _cmac_inputs(rng, mode):
    n, M = 3, 5
    low, high = -np.ones(n), np.ones(n) * 2.0
    offsets = cmac.asymmetric_offsets(C, n)
    obs = rng.uniform(-1.5, 2.5, n)  # inside and outside the range (clipped)
    return obs, low, high, offsets, M, mode


def case_cmac_active_cells(rng):
    mode = int(rng.choice([cmac.HASH_PAPER, cmac.HASH_MIXED_RADIX, cmac.HASH_HASH]))
    obs, low, high, offsets, M, mode = _cmac_inputs(rng, mode)
    return (obs, low, high, offsets, M, 37, mode, np.zeros(C, dtype=np.int64)), 0.0


def case_cmac_active_cells_pair(rng):
    mode = int(rng.choice([cmac.HASH_PAPER, cmac.HASH_MIXED_RADIX, cmac.HASH_HASH]))
    obs, low, high, offsets, M, mode = _cmac_inputs(rng, mode)
    addr_const_a = cmac.cmac_address_constant(M, 3, 37, mode)
    addr_const_c = cmac.cmac_address_constant(M, 3, 29, mode)
    return (obs, low, high, offsets, M, 37, 29, mode, addr_const_a, addr_const_c, np.zeros(C, dtype=np.int64),
            np.zeros(C, dtype=np.int64)), 0.0


CASES = {name[len("case_"):]: fn for name, fn in globals().items() if name.startswith("case_")}


def _kernel_and_twin(name):
    for module in KERNEL_MODULES:
        kernel = getattr(module, name, None)
        if kernel is not None and kernel.py_func.__module__ == module.__name__:
            return kernel, getattr(module, f"{name}_reference")
    raise AssertionError(f"no module holds {name}")


def _same(a, b, rtol, what):
    if a is None or b is None:
        assert a is None and b is None, what
    elif isinstance(a, tuple):
        for x, y in zip(a, b, strict=True):
            _same(x, y, rtol, what)
    elif rtol == 0.0:
        np.testing.assert_array_equal(a, b, err_msg=what)
    else:
        np.testing.assert_allclose(a, b, rtol=rtol, atol=1e-13, err_msg=what)


@pytest.mark.parametrize("name", sorted(CASES))
def test_kernel_equals_its_twin(name):
    kernel, twin = _kernel_and_twin(name)
    rng = np.random.default_rng(abs(hash(name)) % 2**32)
    for _ in range(40):
        args, rtol = CASES[name](rng)
        mine, theirs = copy.deepcopy(args), copy.deepcopy(args)
        _same(kernel(*mine), twin(*theirs), rtol, f"{name}: return value")
        names = list(inspect.signature(kernel.py_func).parameters)
        for arg, x, y in zip(names, mine, theirs):
            if arg == "support":  # a count, then that many indices (the rest is stale)
                x, y = x[: x[0] + 1], y[: y[0] + 1]
            if isinstance(x, np.ndarray) and arg not in SCRATCH:
                _same(x, y, rtol, f"{name}: argument {arg}")


def test_every_public_kernel_has_a_twin_case():
    missing = []
    for module in KERNEL_MODULES:
        for name, obj in vars(module).items():
            if name.startswith("_") or not hasattr(obj, "py_func") or name in HELPERS:
                continue
            if obj.py_func.__module__ != module.__name__:
                continue  # imported from another module
            if name not in CASES or not hasattr(module, f"{name}_reference"):
                missing.append(f"{module.__name__}.{name}")
    assert missing == []
