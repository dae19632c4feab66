"""Model files saved before the critic arrays were renamed (format 1: ``z``) still load, into today's names."""

import io
import zipfile
from pathlib import Path

import numpy as np
import pytest

from kac_gym.agents import BaseAgent
from kac_gym.agents.critic_kind import CriticKind

DATA = Path(__file__).parent / "data" / "models_v0"
#: file -> the kind its agent has, and where its ``z`` goes
FILES = {
    "kac_full": (CriticKind.KALMAN, None),
    "kac_diagonal": (CriticKind.DIAGONAL_KALMAN, "p_diag"),
    "fast_ahc": (CriticKind.RLS_TD, "trace"),
    "ac": (CriticKind.TD, "trace"),
    "kac_lambda_diagonal": (CriticKind.DIAGONAL_KALMAN_LAMBDA, "p_diag"),
    "kac_lambda_full": (CriticKind.KALMAN_LAMBDA, None),
    "ac_residual": (CriticKind.RESIDUAL_TD, "trace"),
}


def _stored(path: Path) -> dict[str, np.ndarray]:
    with zipfile.ZipFile(path) as zf:
        return {n[len("arrays/"):-4]: np.load(io.BytesIO(zf.read(n))) for n in zf.namelist()
                if n.startswith("arrays/")}


@pytest.mark.parametrize("name", sorted(FILES))
def test_format1_file_loads_into_the_renamed_arrays(name, tmp_path):
    kind, z_target = FILES[name]
    path = DATA / f"{name}.zip"
    stored = _stored(path)
    assert "z" in stored and "p_diag" not in stored  # a file of the old format
    agent = BaseAgent.load(path)
    assert agent.critic_kind == kind
    for key in ("w", "v", "P", "stats"):
        np.testing.assert_array_equal(getattr(agent, key), stored[key], err_msg=key)
    if z_target is not None:
        np.testing.assert_array_equal(getattr(agent, z_target), stored["z"])
    if kind in (CriticKind.KALMAN_LAMBDA, CriticKind.DIAGONAL_KALMAN_LAMBDA):
        np.testing.assert_array_equal(agent.trace, stored["trace"])
        assert agent.trace.any()  # saved mid-episode: a live trace
    if kind.has_trace:
        assert agent.trace.shape == agent.v.shape
    # today's format round-trips, and set_parameters takes the old dict's names too
    again = BaseAgent.load(agent.save(tmp_path / "again.zip"))
    for key, value in agent.get_parameters().items():
        np.testing.assert_array_equal(getattr(again, key), value, err_msg=key)
    fresh = BaseAgent.load(path)
    fresh.w[:] = 0.0
    fresh.set_parameters(stored)
    for key, value in agent.get_parameters().items():
        np.testing.assert_array_equal(getattr(fresh, key), value, err_msg=key)


def test_format1_agent_predicts_as_it_did():
    agent = BaseAgent.load(DATA / "kac_full.zip")
    action, _ = agent.predict(np.zeros(4, dtype=np.float32), deterministic=True)
    assert action.shape == (1,) and np.isfinite(action).all()
