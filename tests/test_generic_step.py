"""The options of the generic preset (off the paper's tasks): TD-error scale, clipping-aware actor, wiring."""

import numpy as np
import pytest

from kac_gym import ACAgent, FastAHCAgent, KACAgent
from kac_gym.agents.api.generic_preset import FULL_P_MAX_CELLS, GENERIC_PRESET
from kac_gym.agents.kernels.actor import act, actor_update
from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.kernels.td_error import scaled_td_error, scaled_td_error_reference


def _update(w, idx, delta, a_noisy, a_mean, sigma, alpha, clip):
    actor_update(w, idx, delta, a_noisy, a_mean, sigma, alpha, clip, -1.0, 1.0)


def test_td_error_scale_by_hand():
    stats = np.zeros(2)
    # first step: rate 1 / 1, s^2 = 4, delta / s = 1
    assert scaled_td_error(2.0, stats, 0.01) == pytest.approx(1.0, rel=1e-7)
    # second: rate max(0.01, 1 / 2) = 0.5, s^2 = 4 + 0.5 (16 - 4) = 10
    assert scaled_td_error(4.0, stats, 0.01) == pytest.approx(4.0 / np.sqrt(10.0), rel=1e-7)
    np.testing.assert_allclose(stats, [10.0, 2.0])
    assert scaled_td_error(3.0, np.zeros(2), 0.0) == 3.0  # off
    a, b = np.zeros(2), np.zeros(2)
    for delta in np.random.default_rng(0).standard_normal(50) * 10:
        assert scaled_td_error(delta, a, 0.05) == scaled_td_error_reference(delta, b, 0.05)
    np.testing.assert_array_equal(a, b)


def test_clipping_aware_actor_by_hand():
    w, idx = np.zeros(4), np.array([1, 1, 2])
    w[1] = 0.6  # a = 0.6 + 0.6 + 0 = 1.2, above the bound 1
    # the update uses a' - clip(a) = 1.5 - 1 = 0.5; step = 0.1 * 2 * 0.5 / 0.5 = 0.2 > 0 pushes
    # a saturated mean further out: skipped
    _update(w, idx, 2.0, 1.5, 1.2, 0.5, 0.1, True)
    np.testing.assert_array_equal(w, [0, 0.6, 0, 0])
    # a negative TD error pulls it back: step = 0.1 * -2 * 0.5 / 0.5 = -0.2, once per occurrence
    _update(w, idx, -2.0, 1.5, 1.2, 0.5, 0.1, True)
    np.testing.assert_allclose(w, [0, 0.2, -0.2, 0])
    # without clipping awareness: eq. (13) as printed, step = 0.1 * 2 * 0.3 / 0.5 = 0.12
    w2 = np.zeros(4)
    _update(w2, idx, 2.0, 1.5, 1.2, 0.5, 0.1, False)
    np.testing.assert_allclose(w2, [0, 0.24, 0.12, 0])


def test_clipping_aware_exploration_centres_the_noise_on_the_clipped_mean():
    w, v = np.array([3.0]), np.zeros(1)
    cells = np.array([0])
    a, a_noisy, sigma = act(w, v, cells, cells, 1.0, 0.0, False, True, -1.0, 1.0, 0.5)
    assert (a, sigma) == (3.0, 0.5) and a_noisy == pytest.approx(1.0 + 0.5 * 0.5)
    a, a_noisy, _ = act(w, v, cells, cells, 1.0, 0.0, False, False, -1.0, 1.0, 0.5)
    assert a_noisy == pytest.approx(3.25)


def test_generic_preset_applies_off_the_papers_envs_only():
    kac = KACAgent("Pendulum-v1", seed=0)
    h = kac.hyperparameters
    assert h["hashing"] == "hash" and h["tilings"] == "asymmetric" and h["step_size_per_tiling"]
    assert h["lam"] == GENERIC_PRESET["per_agent"]["KACAgent"]["lam"] > 0
    assert kac.critic_cmac.num_cells > FULL_P_MAX_CELLS and kac.critic_kind == CriticKind.DIAGONAL_KALMAN_LAMBDA
    assert KACAgent("Pendulum-v1", critic_cells=64, seed=0).critic_kind == CriticKind.KALMAN_LAMBDA
    assert ACAgent("Pendulum-v1").hyperparameters["lam"] == GENERIC_PRESET["per_agent"]["ACAgent"]["lam"]
    for env_id in ("KACCartPole-v0", "KACAcrobot-v0"):
        for cls in (KACAgent, FastAHCAgent, ACAgent):
            h = cls(env_id, preset="paper").hyperparameters
            assert h["hashing"] == "paper" and h["tilings"] == "uniform"
            assert not h["step_size_per_tiling"] and h["td_scale_rate"] == 0.0 and not h["clip_aware"]
        h = KACAgent(env_id, preset="paper").hyperparameters
        assert (h["lam"], h["covariance"], h["process_noise"]) == (0.0, "full", 0.0)


@pytest.mark.parametrize("cls,kw", [(KACAgent, {}), (KACAgent, {"critic_cells": 64}),
                                    (FastAHCAgent, {"critic_cells": 64}), (ACAgent, {}),
                                    (ACAgent, {"objective": "residual"})])
def test_generic_learn_is_deterministic_and_saves(cls, kw, tmp_path):
    a = cls("Pendulum-v1", seed=3, **kw).learn(300)
    b = cls("Pendulum-v1", seed=3, **kw).learn(300)
    np.testing.assert_array_equal(a.w, b.w)
    np.testing.assert_array_equal(a.v, b.v)
    assert a.stats[1] == 300 and np.isfinite(a.w).all()
    path = a.save(tmp_path / "agent.zip")
    c = cls.load(path, env="Pendulum-v1")
    np.testing.assert_array_equal(c.trace, a.trace)
    np.testing.assert_array_equal(c.stats, a.stats)
    assert c.hyperparameters == a.hyperparameters
