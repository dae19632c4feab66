"""No-learning controls for the trial protocols: what a policy that does not learn achieves.

A success rate says something about learning only if a policy that does not
learn fails. Two controls run the same protocols (``learn_trials``) as the
agents:

- :class:`FrozenAgent` (``"frozen"``): KAC's initial policy with no updates,
  ``alpha = 0`` (eq. 13 leaves ``w = 0``) and ``beta = 0`` (``P0 = 0``: the
  Kalman gain of eq. 5 is 0, ``v`` stays 0). Its action is the exploration
  noise alone, ``a' = n``, ``n ~ N(0, sigma(V = 0))`` of eq. (12), which is
  the initial behaviour of all three agents (they share the actor and start
  with ``w = v = 0``). Kept on a diagonal P (identical, and O(C)).
- :class:`RandomAgent` (``"random"``): uniform random actions over the env's
  whole action box (torques uniform over ``[-max_torque, max_torque]``).
"""

from __future__ import annotations

import numbers
import time

import numpy as np

from kac_gym.agents.api.base_agent import register_agent_class, seeded_streams
from kac_gym.agents.loops.fused_loop import protocol_params, run_trials_kernel, trial_buffers
from kac_gym.agents.api.kac import KACAgent
from kac_gym.agents.api.trials import TrialsResult, reset_distribution, trial_protocol
from kac_gym.agents.api.hyperparameter_checks import if_missing
from kac_gym.agents.limits import MAX_STEPS, MAX_TRIALS, check_int
from kac_gym.jit import ensure_compiled


@register_agent_class
class FrozenAgent(KACAgent):
    """No-learning control: KAC with ``alpha = 0`` and ``beta = 0`` (module docstring).

    Takes every argument of :class:`~kac_gym.agents.api.kac.KACAgent` except
    ``alpha``, ``beta`` and ``covariance``, which it fixes (``TypeError`` if given).
    """

    #: the arguments this control fixes (lam, process_noise: the paper's critic)
    fixed_hyperparameters = ("alpha", "beta", "covariance", "lam", "process_noise")

    def __init__(self, env, **kwargs) -> None:
        fixed = sorted(set(self.fixed_hyperparameters) & set(kwargs))
        if fixed:
            raise TypeError(f"FrozenAgent fixes alpha = 0, beta = 0, covariance, lam and process_noise; "
                            f"got {fixed}")
        super().__init__(env, alpha=0.0, beta=0.0, covariance="diagonal", lam=0.0, process_noise=0.0,
                         **kwargs)

    def _validate_own(self, h: dict) -> None:
        zero = [h["beta"], if_missing(h, "lam", 0.0), if_missing(h, "process_noise", 0.0)]
        if (h["alpha"] != 0.0 or h["covariance"] != "diagonal"
                or not all(isinstance(x, numbers.Real) and not isinstance(x, bool) and x == 0
                           for x in zero)):
            raise ValueError("FrozenAgent needs alpha = 0, beta = 0, covariance = 'diagonal', "
                             "lam = 0 and process_noise = 0")
        h["beta"] = 0.0
        h["lam"] = 0.0
        h["process_noise"] = 0.0


class RandomAgent:
    """No-learning control: actions uniform over the env's action box (module docstring).

    Runs the trial protocols of the paper's two envs (:meth:`learn_trials`,
    compiled); :meth:`predict` draws one action. No hyperparameters.

    Args:
        env: ``KACCartPole-v0`` / ``KACAcrobot-v0`` (an env or its id).
        seed: seeds the action stream and the env's first reset.
        verbose: accepted for API symmetry; unused.
    """

    def __init__(self, env, *, seed: int | None = None, verbose: int = 0) -> None:
        import gymnasium as gym

        self.env = gym.make(env) if isinstance(env, str) else env
        self.seed = seed
        self.rng, self._env_seed = seeded_streams(seed)  # as the agents seed theirs
        self.action_space = self.env.action_space
        self.num_timesteps = 0
        self.hyperparameters: dict = {}  # none: kept for the benchmark's records

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False):
        """A uniform random action in the env's action box (or of its Discrete actions, int64), ``(action, None)``."""
        import gymnasium as gym

        if isinstance(self.action_space, gym.spaces.Discrete):
            return np.asarray(int(self.action_space.start) + self.rng.integers(int(self.action_space.n)),
                              dtype=np.int64), None
        low, high = self.action_space.low, self.action_space.high
        return (low + (high - low) * self.rng.uniform(0.0, 1.0, size=low.shape)).astype(low.dtype), None

    def learn_trials(self, max_trials: int, max_steps: int | None = None, stop_on_success: bool = True,
                     record_trajectory: bool = True, total_timesteps: int | None = None,
                     reset_options: dict | None = None) -> TrialsResult:
        """The protocol of :meth:`BaseAgent.learn_trials <kac_gym.agents.api.base_agent.BaseAgent.learn_trials>`, with random actions."""
        if total_timesteps is not None:
            raise ValueError("RandomAgent.learn_trials does not take total_timesteps")
        base = self.env.unwrapped
        env_kind, success_on_goal, default_steps = trial_protocol(base, "RandomAgent.learn_trials")
        if not (np.all(self.action_space.low == -1.0) and np.all(self.action_space.high == 1.0)):
            raise ValueError("RandomAgent expects the envs' Box(-1, 1) action space")
        max_trials = check_int("max_trials", max_trials, maximum=MAX_TRIALS)
        max_steps = check_int("max_steps", default_steps if max_steps is None else max_steps,
                               maximum=MAX_STEPS)
        low, high, draw, cast32 = reset_distribution(env_kind, base, reset_options)
        if self._env_seed is not None:
            self.env.reset(seed=self._env_seed, options=reset_options)
            self._env_seed = None
        else:
            self.env.reset(options=reset_options)
        n_obs = base.observation_space.shape[0]
        buffers = trial_buffers(max_trials, max_steps, n_obs)
        trial_steps, trial_success, traj, traj_actions = buffers[:4]
        state = np.array(base.state, dtype=np.float64)
        lparams = protocol_params(max_trials, max_steps, 0, stop_on_success, success_on_goal, draw, cast32)
        # the fused loop of the agents with random actions: the agent's arrays are placeholders it never reads
        f1, f2, i1 = np.zeros(1), np.zeros((1, 1)), np.zeros(1, dtype=np.int64)
        args = (base.params, state, base.np_random, low, high, self.rng, f1, f2, f1, f1, i1, f1, f1, f1,
                f1, f1, f2, np.zeros(7, dtype=np.int64), np.zeros(17), lparams, *buffers,
                np.empty(n_obs), i1, i1, i1, i1)
        loop = run_trials_kernel(env_kind, 0, 0, random_actions=True)
        compile_s = ensure_compiled(loop, args)
        start = time.perf_counter()
        n_trials, env_steps, traj_len, _ = loop(*args)
        wall = time.perf_counter() - start
        base.state = state
        self.num_timesteps += int(env_steps)
        return TrialsResult(
            trial_steps=trial_steps[:n_trials].copy(), trial_success=trial_success[:n_trials].copy(),
            env_steps=int(env_steps), trajectory=traj[: traj_len + 1].copy() if record_trajectory else None,
            actions=traj_actions[:traj_len].copy() if record_trajectory else None, wall_s=wall,
            compile_s=compile_s)
