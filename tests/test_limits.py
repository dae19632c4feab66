"""The documented caps (kac_gym.agents.limits): refused before allocating, and no CMAC overflow within them."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import kac_gym  # noqa: F401
from kac_gym.agents import CMAC, ACAgent, FastAHCAgent, KACAgent
from kac_gym.agents import limits
from kac_gym.agents.kernels.cmac import HASHING_MODES, cmac_active_cells, cmac_active_cells_reference

# ----------------------------------------------------------------------------- item 1

@pytest.mark.parametrize("M", [3 * 2**60, 2**62, limits.MAX_PARTITIONS + 1])
def test_huge_n_partitions_is_refused(M):
    """The old code built this agent and its kernels wrote w[negative index] (SIGSEGV)."""
    with pytest.raises(ValueError, match="n_partitions.*<= 1048576"):
        KACAgent("KACCartPole-v0", n_partitions=M)
    with pytest.raises(ValueError, match="M must be <="):
        CMAC([0.0], [1.0], M=M, C=4, N=30)


def test_other_sizes_are_capped():
    with pytest.raises(ValueError, match="n_tilings"):
        KACAgent("KACCartPole-v0", n_tilings=limits.MAX_TILINGS + 1)
    with pytest.raises(ValueError, match="actor_cells"):
        KACAgent("KACCartPole-v0", actor_cells=2**62)
    with pytest.raises(ValueError, match="MAX_CELLS"):
        KACAgent("KACCartPole-v0", hashing="none", n_partitions=100, covariance="diagonal")


def _bounds_strategy():
    """(M, N, C, n, mode): sizes at and near the caps, plus small ones."""
    size = lambda cap: st.one_of(st.integers(1, 64), st.integers(cap - 64, cap), st.just(cap))  # noqa: E731
    return st.tuples(size(limits.MAX_PARTITIONS), size(limits.MAX_CELLS), st.integers(1, 8),
                     st.integers(1, 6), st.sampled_from(["paper", "mixed_radix", "hash"]))


def _obs_strategy(n):
    finite = st.floats(-1e300, 1e300, allow_nan=False)
    edge = st.sampled_from([-1.0, 1.0, 0.0, -1e308, 1e308, np.nextafter(1.0, 2.0)])
    return st.lists(st.one_of(finite, edge), min_size=n, max_size=n)


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(sizes=_bounds_strategy(), data=st.data())
def test_cmac_cells_in_range_at_the_bounds(sizes, data):
    """Every accepted (M, N, C, n, mode) gives cells in [0, N), equal to the exact reference."""
    M, N, C, n, hashing = sizes
    obs = np.array(data.draw(_obs_strategy(n)))
    cmac = CMAC(-np.ones(n), np.ones(n), M=M, C=C, N=N, hashing=hashing)
    out = np.empty(C, dtype=np.int64)
    cmac_active_cells(obs, cmac.low, cmac.high, cmac.offsets, M, N, cmac.mode, out)
    ref = np.empty(C, dtype=np.int64)
    cmac_active_cells_reference(obs, cmac.low, cmac.high, cmac.offsets, M, N, cmac.mode, ref)
    assert np.all((0 <= out) & (out < N))
    np.testing.assert_array_equal(out, ref)


@pytest.mark.parametrize("M,C,n", [(1, 1024, 1), (4095, 1, 2), (limits.MAX_PARTITIONS - 1, 16, 1)])
def test_unhashed_cmac_at_its_cap(M, C, n):
    cmac = CMAC(-np.ones(n), np.ones(n), M=M, C=C, hashing="none")
    assert cmac.N <= limits.MAX_CELLS
    for x in (-1.0, 1.0, 0.3):
        cells = cmac.active_cells(np.full(n, x))
        assert np.all((0 <= cells) & (cells < cmac.N))
    assert HASHING_MODES["none"] == cmac.mode


# ----------------------------------------------------------------------------- item 5

def test_fast_ahc_huge_covariance_is_refused():
    """The old code tried to allocate 18.6 GiB."""
    with pytest.raises(ValueError, match="MAX_FULL_COVARIANCE_CELLS"):
        FastAHCAgent("KACCartPole-v0", critic_cells=50000)


def test_ac_with_a_billion_cells_is_refused():
    with pytest.raises(ValueError, match="critic_cells must be <= 16777216"):
        ACAgent("KACCartPole-v0", critic_cells=10**9)


def test_learn_trials_caps_steps_and_trials():
    agent = KACAgent("KACCartPole-v0", seed=0)
    with pytest.raises(ValueError, match="max_steps must be <= 4194304"):
        agent.learn_trials(1, max_steps=10**10)
    with pytest.raises(ValueError, match="max_trials must be <="):
        agent.learn_trials(10**12)
    with pytest.raises(ValueError, match="total_timesteps"):
        agent.learn(10**20)


def test_huge_float_hyperparameter_is_a_value_error():
    with pytest.raises(ValueError, match="alpha"):
        KACAgent("KACCartPole-v0", alpha=10**400)
