"""``agent.policy``: SB3's ``model.policy`` for the agents, a small view of the agent's actor and critic.

SB3 code reads ``model.policy`` to predict (``model.policy.predict(obs)``),
to switch the training mode (``set_training_mode``) and to print the
network. The agents have no torch module: their policy is a linear Gaussian
actor and a linear critic over CMAC features, held by the agent itself. So
:class:`CMACPolicy` holds no arrays of its own; it is a view of the agent
(``predict`` is the agent's, its weights are the agent's ``w`` and ``v``)
with a readable ``repr``. It is not a ``torch.nn.Module``: ``parameters()``,
``state_dict()`` and ``.to(device)`` do not exist (use
``agent.get_parameters()`` and ``agent.save``).
"""

from __future__ import annotations

from kac_gym.agents.critic_kind import CriticKind

__all__ = ["CMACPolicy"]


class CMACPolicy:
    """The policy of an agent, as SB3's ``model.policy`` exposes it (a view: it follows the agent)."""

    def __init__(self, agent) -> None:
        self._agent = agent
        #: SB3's flag; the agents learn only inside ``learn`` / ``learn_trials``, so it changes nothing
        self.training = True

    @property
    def observation_space(self):
        return self._agent.observation_space

    @property
    def action_space(self):
        return self._agent.action_space

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False):
        """SB3's ``policy.predict``: the agent's :meth:`~kac_gym.agents.api.base_agent.BaseAgent.predict`."""
        return self._agent.predict(observation, state, episode_start, deterministic)

    def set_training_mode(self, mode: bool) -> None:
        """SB3's switch of dropout / batch norm: recorded in ``training``; nothing else changes."""
        self.training = bool(mode)

    def __repr__(self) -> str:
        agent, h = self._agent, self._agent.hyperparameters
        return (f"CMACPolicy(\n"
                f"  actor:  w {tuple(agent.w.shape)}, Gaussian with mean w . phi(s), "
                f"action_scale={h['action_scale']!r}\n"
                f"  critic: v {tuple(agent.v.shape)}, V(s) = v . phi(s), {type(agent).__name__}'s "
                f"{CriticKind(agent.critic_kind).name} update\n"
                f"  CMAC:   {h['n_tilings']} tilings x {h['n_partitions']} partitions of "
                f"{agent.observation_space.shape[0]} inputs; actor {agent.actor_cmac.num_cells} cells, "
                f"critic {agent.critic_cmac.num_cells} cells\n"
                f")")
