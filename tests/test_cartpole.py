"""KACCartPole-v0 dynamics: Gymnasium cross-check, friction equations, kernel vs reference."""

import math

import numpy as np
import pytest
from gymnasium.envs.classic_control import CartPoleEnv

from kac_gym.envs import KACCartPoleEnv
from kac_gym.envs.cartpole_dynamics import (
    FRICTION_BARTO1983,
    FRICTION_FLORIAN,
    FRICTION_NONE,
    N_PARAMS,
    P_FRICTION,
    P_THETA_THRESHOLD,
    P_X_THRESHOLD,
    cartpole_step,
    cartpole_step_reference,
    make_cartpole_params,
)

G, M_C, M, L, F_MAG, TAU, MU_C, MU_P = 9.8, 1.0, 0.1, 0.5, 10.0, 0.02, 0.0005, 0.000002


def test_bit_for_bit_against_gymnasium_cartpole_v1():
    """friction="none", 12 degrees, actions +-1: same states, rewards and terminations as CartPole-v1."""
    rng = np.random.default_rng(12345)
    kac = KACCartPoleEnv(friction="none", theta_threshold_deg=12)
    ref = CartPoleEnv(sutton_barto_reward=True)
    kac.reset(seed=0)
    total_steps = failures = 0
    for episode in range(60):
        ref.reset(seed=episode)
        start = rng.uniform(-0.05, 0.05, size=4)
        kac.unwrapped.state = start.copy()
        ref.unwrapped.state = start.copy()
        explore = 0.1 + 0.4 * (episode % 3)  # some long, some short episodes
        for t in range(1000):
            s = kac.state
            push_right = (s[2] + 0.5 * s[3] > 0) != (rng.random() < explore)
            _, reward, terminated, truncated, _ = kac.step(np.array([1.0 if push_right else -1.0], np.float32))
            _, ref_reward, ref_terminated, _, _ = ref.step(1 if push_right else 0)
            total_steps += 1
            assert np.array_equal(kac.state, ref.state), (episode, t, kac.state - ref.state)
            assert terminated == ref_terminated and not truncated
            assert reward == (-1.0 if ref_terminated else 0.0) == ref_reward
            if terminated:
                failures += 1
                break
    assert failures >= 30 and total_steps > 3000


def _spec_barto(state, force):
    """docs/physics.md (corrected Barto et al. 1983), written out once more."""
    x, x_dot, th, th_dot = state
    sgn = np.sign(x_dot)
    th_acc = (
        G * math.sin(th)
        + math.cos(th) * ((-force - M * L * th_dot**2 * math.sin(th) + MU_C * sgn) / (M_C + M))
        - MU_P * th_dot / (M * L)
    ) / (L * (4.0 / 3.0 - M * math.cos(th) ** 2 / (M_C + M)))
    x_acc = (force + M * L * (th_dot**2 * math.sin(th) - th_acc * math.cos(th)) - MU_C * sgn) / (M_C + M)
    return x_acc, th_acc


def _florian(state, force):
    """Florian (2007) friction model, closed form, sgn(N_c) guessed +1 and corrected once."""
    x, x_dot, th, th_dot = state
    s_th, c_th = math.sin(th), math.cos(th)
    for sgn_n in (1.0, -1.0):
        s = sgn_n * np.sign(x_dot)
        th_acc = (
            G * s_th
            + c_th * ((-force - M * L * th_dot**2 * (s_th + MU_C * s * c_th)) / (M_C + M) + MU_C * G * s)
            - MU_P * th_dot / (M * L)
        ) / (L * (4.0 / 3.0 - M * c_th / (M_C + M) * (c_th - MU_C * s * s_th)))
        n_c = (M_C + M) * G - M * L * (th_acc * s_th + th_dot**2 * c_th)
        if n_c >= 0.0 or sgn_n < 0:
            break
    x_acc = (force + M * L * (th_dot**2 * s_th - th_acc * c_th) - MU_C * n_c * s) / (M_C + M)
    return x_acc, th_acc


def _newton_euler(state, force, friction, sgn_n=1.0):
    """Accelerations from the free-body equations of cart and pole (a linear solve).

    Unknowns [x_acc, th_acc, H, V, N]: H, V the force of the cart on the pole,
    N the normal force of the track on the cart, I = m l^2 / 3.
    """
    _, x_dot, th, th_dot = state
    s_th, c_th, sx = math.sin(th), math.cos(th), np.sign(x_dot)
    inertia = M * L**2 / 3.0
    a = np.zeros((5, 5))
    b = np.zeros(5)
    a[0] = [M, M * L * c_th, -1.0, 0.0, 0.0]  # pole, horizontal
    b[0] = M * L * s_th * th_dot**2
    a[1] = [0.0, -M * L * s_th, 0.0, -1.0, 0.0]  # pole, vertical
    b[1] = M * L * c_th * th_dot**2 - M * G
    a[2] = [0.0, inertia, L * c_th, -L * s_th, 0.0]  # pole, rotation about its centre of mass
    b[2] = -MU_P * th_dot
    a[4] = [0.0, 0.0, 0.0, -1.0, 1.0]  # cart, vertical
    b[4] = M_C * G
    a[3] = [M_C, 0.0, 1.0, 0.0, 0.0]  # cart, horizontal
    if friction == "florian":  # Coulomb friction mu_c |N| sgn(x_dot)
        a[3, 4] = MU_C * sgn_n * sx
        b[3] = force
    else:  # constant friction force mu_c sgn(x_dot)
        b[3] = force - MU_C * sx
    x_acc, th_acc, _, _, normal = np.linalg.solve(a, b)
    return x_acc, th_acc, normal


def _euler(state, x_acc, th_acc):
    x, x_dot, th, th_dot = state
    return np.array([x + TAU * x_dot, x_dot + TAU * x_acc, th + TAU * th_dot, th_dot + TAU * th_acc])


STATES = [
    [0.0, 0.0, 0.0, 0.0],
    [0.1, 0.5, 0.05, -0.3],
    [-1.0, -1.2, -0.08, 0.7],
    [2.0, 0.3, 0.02, 1.5],
    [0.0, -0.4, 0.6, -2.0],
]


@pytest.mark.parametrize("friction", ["barto1983", "florian"])
@pytest.mark.parametrize("state", STATES)
@pytest.mark.parametrize("action", [-1.0, -0.3, 0.0, 0.7, 1.0])
def test_friction_step_matches_equations(friction, state, action):
    env = KACCartPoleEnv(friction=friction)
    env.reset(seed=0)
    env.unwrapped.state = np.array(state, dtype=np.float64)
    env.step(np.array([action], np.float32))
    force = F_MAG * float(np.float32(action))
    closed_form = _spec_barto if friction == "barto1983" else _florian
    np.testing.assert_allclose(env.state, _euler(state, *closed_form(state, force)), rtol=0, atol=1e-12)
    x_acc, th_acc, normal = _newton_euler(state, force, friction)
    assert normal > 0
    np.testing.assert_allclose(env.state, _euler(state, x_acc, th_acc), rtol=0, atol=1e-12)


def test_florian_negative_normal_force_branch():
    """A pole spinning fast enough lifts the cart: N_c < 0, the sign of the friction flips."""
    state = np.array([0.0, 1.0, 0.1, 20.0])
    params = make_cartpole_params(friction="florian")
    out = state.copy()
    cartpole_step(out, 0.5, params)
    x_acc, th_acc, normal = _newton_euler(state, 5.0, "florian", sgn_n=-1.0)
    assert normal < 0
    np.testing.assert_allclose(out, _euler(state, x_acc, th_acc), rtol=0, atol=1e-12)
    np.testing.assert_allclose(out, _euler(state, *_florian(state, 5.0)), rtol=0, atol=1e-12)


def test_friction_changes_the_trajectory():
    finals = {}
    for friction in ("none", "barto1983", "florian"):
        env = KACCartPoleEnv(friction=friction, theta_threshold_deg=90, x_threshold=100)
        env.reset(seed=0)
        env.unwrapped.state = np.array([0.0, 0.5, 0.01, 0.2])
        for _ in range(200):
            env.step(np.array([0.1], np.float32))
        finals[friction] = env.state.copy()
    assert not np.allclose(finals["none"], finals["barto1983"], rtol=0, atol=1e-6)
    assert not np.allclose(finals["none"], finals["florian"], rtol=0, atol=1e-6)
    assert not np.allclose(finals["barto1983"], finals["florian"], rtol=0, atol=1e-6)


@pytest.mark.parametrize("mode", [FRICTION_NONE, FRICTION_BARTO1983, FRICTION_FLORIAN])
def test_kernel_matches_reference(mode):
    rng = np.random.default_rng(mode)
    params = make_cartpole_params(friction=mode)
    assert params.shape == (N_PARAMS,) and params.dtype == np.float64 and params[P_FRICTION] == mode
    for _ in range(3000):
        state = rng.uniform(-1, 1, 4) * np.array([3.0, 2.0, 0.2, 2.0])
        action = float(rng.uniform(-1, 1))
        fast, slow = state.copy(), state.copy()
        assert cartpole_step(fast, action, params) == cartpole_step_reference(slow, action, params)
        assert np.array_equal(fast, slow)


def test_failure_reward_and_thresholds():
    params = make_cartpole_params()
    assert params[P_THETA_THRESHOLD] == 5.0 * 2 * math.pi / 360 and params[P_X_THRESHOLD] == 2.4
    inside = np.array([0.0, 0.0, 0.01, 0.0])
    assert cartpole_step(inside, 0.0, params) == (0.0, False)
    past_angle = np.array([0.0, 0.0, math.radians(5.0) - 1e-4, 1.0])
    assert cartpole_step(past_angle, 0.0, params) == (-1.0, True)
    past_track = np.array([-2.39, -1.0, 0.0, 0.0])
    assert cartpole_step(past_track, 0.0, params) == (-1.0, True)
    env = KACCartPoleEnv(theta_threshold_deg=12.0, x_threshold=1.0)
    assert env.theta_threshold_radians == 12 * 2 * math.pi / 360
    assert env.params[P_X_THRESHOLD] == 1.0


def test_invalid_arguments():
    with pytest.raises(ValueError, match="friction"):
        KACCartPoleEnv(friction="coulomb")
    with pytest.raises(ValueError, match="theta_threshold_deg"):
        KACCartPoleEnv(theta_threshold_deg=-1.0)
    with pytest.raises(ValueError, match="x_threshold"):
        KACCartPoleEnv(x_threshold=float("nan"))
    with pytest.raises(ValueError, match="friction"):
        make_cartpole_params(friction=7)


def test_attribute_change_takes_effect_at_reset():
    env = KACCartPoleEnv()
    env.force_mag = 20.0
    env.reset(seed=0)
    env.unwrapped.state = np.zeros(4)
    env.step(np.array([1.0], np.float32))
    x_acc, _ = _spec_barto([0.0, 0.0, 0.0, 0.0], 20.0)
    assert env.state[1] == pytest.approx(TAU * x_acc, abs=1e-15)


def test_kernel_does_not_allocate():
    """Called from compiled code (as the fused training loop does), the step allocates nothing."""
    from nrt_stats import run_with_nrt_stats

    code = (
        "import numba, numpy as np\n"
        "from numba.core.runtime import rtsys\n"
        "from kac_gym.envs.cartpole_dynamics import cartpole_step, make_cartpole_params\n"
        "@numba.njit\n"
        "def loop(state, params, n):\n"
        "    total = 0.0\n"
        "    for i in range(n):\n"
        "        total += cartpole_step(state, 0.3, params)[0]\n"
        "        state[:] = 0.0\n"
        "    return total\n"
        "state = np.zeros(4)\n"
        "for friction in ('none', 'barto1983', 'florian'):\n"
        "    params = make_cartpole_params(friction=friction)\n"
        "    loop(state, params, 1)\n"
        "    before = rtsys.get_allocation_stats().alloc\n"
        "    loop(state, params, 1000)\n"
        "    print(friction, rtsys.get_allocation_stats().alloc - before)\n"
    )
    stdout = run_with_nrt_stats(code)
    # at most the one boundary allocation per array argument, independent of the 1000 steps
    assert all(int(line.split()[1]) <= 2 for line in stdout.splitlines()), stdout
