"""Gaussian actor: exploration sigma (eq. 12), policy-gradient update (eq. 13), outputs."""

import warnings

import numpy as np
import pytest

from kac_gym.agents.kernels.actor import (
    actor_update,
    actor_update_reference,
    exploration_sigma,
    exploration_sigma_reference,
    linear_output,
    linear_output_reference,
)


def test_exploration_sigma_values():
    k1, k2 = 0.4, 0.5
    assert exploration_sigma(0.0, k1, k2) == pytest.approx(0.2, rel=1e-15)
    assert exploration_sigma(-2.0, k1, k2) == pytest.approx(k1 / (1 + np.exp(-1.0)), rel=1e-14)
    assert exploration_sigma(2.0, k1, k2) == pytest.approx(k1 / (1 + np.exp(1.0)), rel=1e-14)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert exploration_sigma(1e6, k1, k2) == 0.0
        assert exploration_sigma(-1e6, k1, k2) == k1
        assert exploration_sigma_reference(1e6, k1, k2) == 0.0
        assert exploration_sigma_reference(-1e6, k1, k2) == k1
    values = np.linspace(-40, 40, 101)
    sigmas = np.array([exploration_sigma(x, k1, k2) for x in values])
    assert np.all(np.diff(sigmas) < 0) and np.all(sigmas > 0)


def test_exploration_sigma_equals_reference():
    rng = np.random.default_rng(0)
    for value in np.concatenate([rng.normal(0, 3, 200), rng.normal(0, 500, 50)]):
        k1, k2 = rng.uniform(0.01, 2), rng.uniform(0.01, 3)
        assert exploration_sigma(value, k1, k2) == pytest.approx(
            exploration_sigma_reference(value, k1, k2), rel=1e-13, abs=1e-300)


def test_actor_update_by_hand_counts_repeated_cells():
    w = np.zeros(5)
    actor_update(w, np.array([1, 3, 3, 4]), 0.5, 0.3, 0.1, 0.4, 2.0, False, -1.0, 1.0)
    step = 2.0 * 0.5 * (0.3 - 0.1) / 0.4  # 0.5
    np.testing.assert_allclose(w, [0.0, step, 0.0, 2 * step, step], rtol=1e-15)


def test_actor_update_and_linear_output_equal_reference():
    rng = np.random.default_rng(1)
    N, C = 80, 4
    w = rng.standard_normal(N)
    w2 = w.copy()
    for _ in range(200):
        idx = rng.integers(0, N, C)
        idx[2] = idx[0]
        assert linear_output(w, idx) == pytest.approx(linear_output_reference(w, idx), rel=1e-15, abs=1e-15)
        mean = linear_output(w, idx)
        sigma = exploration_sigma(rng.normal(), 0.4, 0.5)
        noisy = mean + sigma * rng.standard_normal()
        delta = rng.standard_normal()
        clip = bool(rng.integers(2))
        actor_update(w, idx, delta, noisy, mean, sigma, 0.5, clip, -0.5, 0.5)
        actor_update_reference(w2, idx, delta, noisy, mean, sigma, 0.5, clip, -0.5, 0.5)
        np.testing.assert_array_equal(w, w2)


def test_linear_output_counts_repeated_cells():
    w = np.array([1.0, 10.0, 100.0])
    assert linear_output(w, np.array([2, 0, 2, 2])) == 301.0
    assert linear_output(w, np.zeros(0, dtype=np.int64)) == 0.0


def test_actor_update_skips_when_sigma_underflows():
    from kac_gym.agents.kernels.actor import actor_update, actor_update_reference, exploration_sigma

    sigma = exploration_sigma(2000.0, 0.4, 0.5)  # k2 V = 1000: exp overflows, sigma -> 0
    assert sigma == 0.0
    for update in (actor_update, actor_update_reference):
        w = np.ones(5)
        update(w, np.array([0, 1]), 1.0, 0.0, 0.0, sigma, 0.5, False, -1.0, 1.0)
        np.testing.assert_array_equal(w, np.ones(5))
