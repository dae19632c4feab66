"""Import-time behaviour: no torch / SB3, registration, gymnasium.make("kac_gym:...")."""

import importlib
import os
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym

REPO_ROOT = Path(__file__).resolve().parents[1]


def _run(code: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run(
        [sys.executable, "-c", code], cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=120
    )


def test_import_does_not_load_torch_or_sb3():
    result = _run(
        "import sys, kac_gym\n"
        "heavy = sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'stable_baselines3', 'pygame'))\n"
        "assert not heavy, heavy\n"
        "print('clean')"
    )
    assert result.returncode == 0, result.stderr
    assert "clean" in result.stdout


def test_make_with_module_prefix_in_a_fresh_process():
    result = _run(
        "import gymnasium as gym, numpy as np\n"
        "for env_id in ('kac_gym:KACCartPole-v0', 'kac_gym:KACAcrobot-v0'):\n"
        "    env = gym.make(env_id)\n"
        "    obs, _ = env.reset(seed=0)\n"
        "    env.step(np.zeros(1, np.float32))\n"
        "    print(env.spec.id, env.spec.max_episode_steps)"
    )
    assert result.returncode == 0, result.stderr
    assert "KACCartPole-v0 12000" in result.stdout and "KACAcrobot-v0 300" in result.stdout


def test_public_names():
    import kac_gym
    import kac_gym.envs

    assert kac_gym.KACCartPoleEnv is kac_gym.envs.KACCartPoleEnv
    assert kac_gym.KACAcrobotEnv is kac_gym.envs.KACAcrobotEnv
    assert {"KACCartPole-v0", "KACAcrobot-v0"} <= set(gym.registry)


def test_reimport_does_not_register_twice():
    import kac_gym.envs

    with warnings.catch_warnings(record=True) as records:
        warnings.simplefilter("always")
        importlib.reload(kac_gym.envs)
    assert not [r for r in records if "registry" in str(r.message) or "Overriding" in str(r.message)]
    assert gym.spec("KACCartPole-v0").max_episode_steps == 12000


def test_old_flat_module_paths_still_import():
    """kac_gym.agents.<module> of the flat layout is the module at its new place (kernels / loops / api)."""
    import kac_gym
    from kac_gym.agents import MOVED_MODULES

    for old, new in MOVED_MODULES.items():
        assert importlib.import_module(f"kac_gym.agents.{old}") is importlib.import_module(f"kac_gym.agents.{new}")
    from kac_gym.agents.cmac import CMAC  # noqa: F401  the import a user wrote
    from kac_gym.agents.kac import KACAgent

    assert KACAgent is kac_gym.KACAgent
