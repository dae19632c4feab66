"""The torque / force bounds as env arguments, the semi-implicit Euler integrator and the energy check."""

import math

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401  (registers the envs)
from kac_gym import ACAgent, FastAHCAgent, KACAgent
from kac_gym.envs import KACAcrobotEnv, KACCartPoleEnv
from kac_gym.envs.acrobot_dynamics import (
    P_MAX_VEL_1,
    P_MAX_VEL_2,
    _dsdt_reference,
    acrobot_step,
    acrobot_step_reference,
    make_acrobot_params,
)
from kac_gym.envs.acrobot_energy import acrobot_energy, unforced_energy
from kac_gym.envs.cartpole_dynamics import cartpole_step, make_cartpole_params

BAD_BOUNDS = [0, 0.0, -1, -2.5, math.nan, math.inf, -math.inf, 10**400, "a", "2.5", None, True, [1.0]]


@pytest.mark.parametrize("env_id, name", [("KACAcrobot-v0", "max_torque"), ("KACCartPole-v0", "force_mag")])
def test_bound_argument_is_accepted_stored_and_round_trips_through_the_spec(env_id, name):
    env = gym.make(env_id, **{name: 2.5})
    assert getattr(env.unwrapped, name) == 2.5
    assert env.spec.kwargs[name] == 2.5
    again = gym.make(env.spec)
    assert getattr(again.unwrapped, name) == 2.5
    env.reset(seed=0)
    env.reset(seed=1)  # reset rebuilds the params from the attributes: the bound stays
    assert getattr(env.unwrapped, name) == 2.5


@pytest.mark.parametrize("bad", BAD_BOUNDS)
@pytest.mark.parametrize("env_id, name", [("KACAcrobot-v0", "max_torque"), ("KACCartPole-v0", "force_mag")])
def test_bad_bounds_are_refused_with_a_clear_error(env_id, name, bad):
    with pytest.raises(ValueError, match=f"{name} must be a finite number > 0"):
        gym.make(env_id, **{name: bad})


@pytest.mark.parametrize("integrator", ["rk4", "euler4", "semi_euler4"])
@pytest.mark.parametrize("k", [0.5, 2.5, 10.0])
def test_acrobot_torque_bound_scales_the_torque(integrator, k):
    """One step with max_torque = k and action a is the step with torque k a (and a = 1 with bound k)."""
    rng = np.random.default_rng(7)
    for _ in range(50):
        state = rng.uniform(-1, 1, 4) * np.array([math.pi, math.pi, 4.0, 9.0])
        a = float(rng.uniform(-1, 1))
        env = KACAcrobotEnv(integrator=integrator, max_torque=k)
        env.reset()
        env.unwrapped.state = state.copy()
        env.step(np.array([a]))
        by_hand = state.copy()
        acrobot_step_reference(by_hand, k * a, make_acrobot_params(integrator=integrator, max_torque=1.0))
        np.testing.assert_allclose(env.unwrapped.state, by_hand, rtol=1e-12, atol=1e-12)
        full = state.copy()
        acrobot_step(full, 1.0, make_acrobot_params(integrator=integrator, max_torque=k))
        unit = state.copy()
        acrobot_step(unit, k, make_acrobot_params(integrator=integrator, max_torque=1.0))
        assert np.array_equal(full, unit)


@pytest.mark.parametrize("k", [2.5, 20.0])
def test_cartpole_force_bound_scales_the_force(k):
    state = np.array([0.1, -0.2, 0.03, 0.1])
    with_bound = state.copy()
    cartpole_step(with_bound, 0.5, make_cartpole_params(force_mag=k))
    unit = state.copy()
    cartpole_step(unit, 0.5 * k, make_cartpole_params(force_mag=1.0))
    assert np.array_equal(with_bound, unit)
    env = KACCartPoleEnv(force_mag=k)
    env.reset(seed=0)
    env.unwrapped.state = state.copy()
    env.step(np.array([0.5]))
    assert np.array_equal(env.unwrapped.state, with_bound)


def test_semi_euler4_is_velocities_first_then_positions_with_the_new_velocities():
    """One 0.2 s step by hand: four sub-steps of 0.05 s, velocities clipped at each."""
    params = make_acrobot_params(integrator="semi_euler4", goal="tip")
    state = np.array([0.4, -0.3, 1.5, -2.0])
    tau = 0.7
    q, dq = state[:2].copy(), state[2:].copy()
    vmax = np.array([params[P_MAX_VEL_1], params[P_MAX_VEL_2]])
    for _ in range(4):
        acc = _dsdt_reference(np.array([*q, *dq, tau]), params)[2:4]
        dq = np.clip(dq + 0.05 * acc, -vmax, vmax)
        q = q + 0.05 * dq
    got = state.copy()
    acrobot_step(got, tau, params)
    np.testing.assert_allclose(got, [*q, *dq], rtol=1e-13, atol=1e-13)
    explicit = state.copy()
    acrobot_step(explicit, tau, make_acrobot_params(integrator="euler4", goal="tip"))
    assert np.abs(explicit - got).max() > 1e-3  # a different scheme, not a relabelled one


def test_semi_euler4_clips_velocities_at_every_sub_step():
    params = make_acrobot_params(integrator="semi_euler4")
    state = np.array([0.0, 0.0, 0.0, 9 * math.pi - 1e-3])
    before = state.copy()
    acrobot_step(state, 1.0, params)
    # the first sub-step's velocity is clipped to 9 pi, so theta2 moves by at most 4 x 0.05 x 9 pi
    assert abs(state[1] - before[1]) <= 4 * 0.05 * 9 * math.pi + 1e-12
    assert abs(state[3]) <= 9 * math.pi


def test_energy_formula_by_hand_and_conserved_by_the_exact_dynamics():
    params = make_acrobot_params()
    # at rest: V = -(m1 lc1 + m2 l1) g cos(t1) - m2 lc2 g cos(t1 + t2) = -(0.5 + 1) 9.8 - 0.5 9.8
    assert acrobot_energy((0.0, 0.0, 0.0, 0.0), params) == pytest.approx(-19.6)
    assert acrobot_energy((math.pi, 0.0, 0.0, 0.0), params) == pytest.approx(19.6)
    # T = 1/2 d3 dt2^2 with d3 = m2 lc2^2 + I2 = 1.25, hanging straight down
    assert acrobot_energy((0.0, 0.0, 0.0, 2.0), params) == pytest.approx(-19.6 + 0.5 * 1.25 * 4)
    # fine RK4 of the equations of motion (no clipping): dE/dt = 0 up to the integration error
    y = np.array([0.8, -0.5, 1.0, -1.0, 0.0])
    e0 = acrobot_energy(y[:4], params)
    h = 1e-3
    for _ in range(2000):
        k1 = _dsdt_reference(y, params)
        k2 = _dsdt_reference(y + h / 2 * k1, params)
        k3 = _dsdt_reference(y + h / 2 * k2, params)
        k4 = _dsdt_reference(y + h * k3, params)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert abs(acrobot_energy(y[:4], params) - e0) < 1e-8


def test_explicit_euler_pumps_energy_semi_implicit_keeps_it():
    start = (0.3, 0.0, 0.0, 0.0)
    e = {name: unforced_energy(name, start, 300) for name in ("rk4", "euler4", "semi_euler4")}
    upright = 19.6
    assert e["euler4"].max() > upright  # swings over the top with no torque at all
    assert np.abs(e["semi_euler4"] - e["semi_euler4"][0]).max() < 0.1
    assert e["rk4"][-1] < e["rk4"][0] and e["rk4"][0] - e["rk4"][-1] < 0.1  # slightly dissipative


@pytest.mark.parametrize("cls", [KACAgent, FastAHCAgent, ACAgent])
def test_presets_keep_the_actor_in_physical_units(cls):
    assert cls("KACAcrobot-v0").hyperparameters["action_scale"] == 1.0  # 1 / 1 N m
    assert cls(gym.make("KACAcrobot-v0", max_torque=2.5)).hyperparameters["action_scale"] == 0.4
    assert cls(gym.make("KACAcrobot-v0", max_torque=4.0)).hyperparameters["action_scale"] == 0.25
    assert cls("KACCartPole-v0").hyperparameters["action_scale"] == 0.1  # 1 / 10 N, exactly
    assert cls(gym.make("KACCartPole-v0", force_mag=20.0)).hyperparameters["action_scale"] == 0.05
    explicit = cls(gym.make("KACCartPole-v0", force_mag=20.0), action_scale=1.0)
    assert explicit.hyperparameters["action_scale"] == 1.0


def test_the_default_acrobot_is_the_documented_reading():
    """The book's acrobot: semi-implicit Euler, 1 N m, with the paper's goal |theta1| >= pi."""
    env = gym.make("KACAcrobot-v0")
    base = env.unwrapped
    assert (base.integrator, base.max_torque, base.goal) == ("semi_euler4", 1.0, "theta1")
    assert env.spec.max_episode_steps == 300
    h = KACAgent(env).hyperparameters
    assert h["action_scale"] == 1.0
    assert "semi_euler4" in KACAcrobotEnv.__doc__ and "``max_torque=1.0``" in KACAcrobotEnv.__doc__
    # the earlier readings stay reachable by arguments
    old = gym.make("KACAcrobot-v0", integrator="euler4", max_torque=2.5).unwrapped
    assert (old.integrator, old.max_torque) == ("euler4", 2.5)
    # the cart-pole's defaults are unchanged: 10 N, sigma as a variance
    cart = KACAgent("KACCartPole-v0").hyperparameters
    assert gym.make("KACCartPole-v0").unwrapped.force_mag == 10.0 and cart["sigma_reading"] == "variance"
