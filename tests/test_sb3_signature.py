"""SB3's call habits: ``Agent("CMACPolicy", env)``, other policies refused, load()'s torch options."""

import io
import inspect

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym import ACAgent, FastAHCAgent, FrozenAgent, KACAgent
from kac_gym.agents.api.sb3_signature import POLICY

AGENTS = [KACAgent, FastAHCAgent, ACAgent, FrozenAgent]


def _same(a, b):
    assert a.hyperparameters == b.hyperparameters
    for name in ("w", "v", "P", "z"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize("cls", AGENTS)
def test_policy_string_first_is_the_same_agent(cls):
    reference = cls("KACCartPole-v0", seed=0).learn(500)
    for agent in (cls(POLICY, "KACCartPole-v0", seed=0),
                  cls(POLICY, gym.make("KACCartPole-v0"), seed=0),
                  cls(policy=POLICY, env="KACCartPole-v0", seed=0),
                  cls(POLICY, env="KACCartPole-v0", seed=0),
                  cls(env="KACCartPole-v0", seed=0)):
        _same(agent.learn(500), reference)


def test_env_id_first_still_works():
    assert KACAgent("KACCartPole-v0").hyperparameters["critic_cells"] == 30
    assert KACAgent("KACAcrobot-v0").hyperparameters["critic_cells"] != 30
    assert KACAgent("kac_gym:KACCartPole-v0").hyperparameters["critic_cells"] == 30
    assert KACAgent("Pendulum-v1").observation_space.shape == (3,)


@pytest.mark.parametrize("policy", ["MlpPolicy", "CnnPolicy", "MultiInputPolicy", "cmacpolicy", "Pendulum-v1"])
@pytest.mark.parametrize("cls", [KACAgent, FastAHCAgent])
def test_other_policies_refused_with_the_right_call(cls, policy):
    name = cls.__name__
    right = f"call {name}('CMACPolicy', env) or {name}(env)"
    with pytest.raises(ValueError, match=rf"has one policy, 'CMACPolicy'.*got '{policy}'") as info:
        cls(policy, "KACCartPole-v0")
    assert right in str(info.value)
    with pytest.raises(ValueError, match="has one policy"):
        cls(policy=policy, env="KACCartPole-v0")


def test_policy_name_without_env():
    for policy in ("MlpPolicy", "SomeOtherPolicy"):  # not env ids: refused as policies
        with pytest.raises(ValueError, match=r"call KACAgent\('CMACPolicy', env\) or KACAgent\(env\)"):
            KACAgent(policy)
    with pytest.raises(TypeError, match=r"KACAgent\('CMACPolicy'\) needs an env"):
        KACAgent(POLICY)


def test_policy_object_and_extra_positionals_refused():
    env = gym.make("KACCartPole-v0")
    with pytest.raises(ValueError, match="has one policy"):
        KACAgent(object, env)
    with pytest.raises(ValueError, match="has one policy"):
        KACAgent(env, env)
    with pytest.raises(TypeError, match="at most two positional"):
        KACAgent(POLICY, env, 0.5)
    with pytest.raises(TypeError, match="multiple values for argument 'env'"):
        KACAgent(POLICY, env, env=env)


def test_signature_and_help_unchanged():
    assert list(inspect.signature(KACAgent).parameters)[:2] == ["env", "beta"]
    assert "CMACPolicy" in KACAgent.__doc__


def test_load_accepts_sb3_options(tmp_path):
    agent = KACAgent(POLICY, "KACCartPole-v0", seed=0).learn(300)
    path = agent.save(tmp_path / "m")
    for kwargs in ({"device": "cpu"}, {"device": "cuda"}, {"device": "auto"},
                   {"custom_objects": {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0}},
                   {"custom_objects": None, "print_system_info": True, "force_reset": False}):
        _same(KACAgent.load(path, **kwargs), agent)
    _same(KACAgent.load(path, env=gym.make("KACCartPole-v0"), device="cpu", custom_objects={}), agent)
    buffer = io.BytesIO()
    agent.save(buffer)
    buffer.seek(0)
    _same(KACAgent.load(buffer, device="cpu"), agent)
    with pytest.raises(TypeError, match="custom_objects must be a dict or None"):
        KACAgent.load(path, custom_objects=["x"])
    with pytest.raises(TypeError):
        KACAgent.load(path, map_location="cpu")  # not an SB3 load option either


def test_sb3_torch_device_object_accepted(tmp_path):
    torch = pytest.importorskip("torch")
    path = KACAgent("KACCartPole-v0", seed=0).save(tmp_path / "m")
    KACAgent.load(path, device=torch.device("cpu"))


@pytest.mark.parametrize("algo", ["kac", "fast-ahc", "ac", "frozen"])
def test_model_policy(algo):
    """SB3 code reads model.policy (predict, set_training_mode, printing); it raised AttributeError
    (issue 29). It is a view of the agent: its predict is the agent's, it follows learning."""
    import numpy as np

    from kac_gym.agents import make_agent

    agent = make_agent(algo, "KACCartPole-v0", seed=0)
    policy = agent.policy
    assert agent.policy is policy and policy.observation_space == agent.observation_space
    if algo != "frozen":
        agent.learn(300)
    obs = np.array([0.1, 0.2, -0.05, 0.3], np.float32)
    action, state = policy.predict(obs, deterministic=True)
    assert state is None and np.array_equal(action, agent.predict(obs, deterministic=True)[0])
    batch, _ = policy.predict(np.stack([obs, -obs]), deterministic=True)
    assert batch.shape == (2, 1)
    policy.set_training_mode(False)
    assert policy.training is False
    text = repr(policy)
    assert text.startswith("CMACPolicy(") and "w (80,)" in text and "v (30,)" in text
    assert "4 tilings x 7 partitions of 4 inputs" in text
    assert max(map(len, text.splitlines())) <= 100
