"""The checks every learned parameter array passes, on ``load()`` and on ``set_parameters()``.

One list, so that an agent can not be given through ``set_parameters`` what
``load()`` refuses in a file:

- every array is finite (no NaN, no infinity: with NaN weights ``predict``
  returned -1.0 without a word);
- a full covariance P (the Kalman critic, ``covariance="full"``) is
  symmetric to 1e-9 relative (the kernels keep P exactly symmetric) and
  positive definite (a Cholesky factorization succeeds);
- a diagonal covariance (``covariance="diagonal"``, held in ``z``) has no
  negative variance.

RLS-TD's P (Fast-AHC) is not symmetric in general, so only its finiteness is
checked. :func:`parameter_problems` returns the problems as
``(name, problem)`` pairs; the callers raise their own error type
(``CorruptModelError`` naming the file's member, ``ValueError``).
"""

from __future__ import annotations

import numpy as np

from kac_gym.agents.critic_kind import CriticKind

__all__ = ["covariance_problem", "parameter_problems"]


def covariance_problem(P: np.ndarray) -> str | None:
    """Why ``P`` (finite) is not a covariance (symmetric, positive definite), or None."""
    scale = max(1.0, float(np.abs(P).max()))
    if float(np.abs(P - P.T).max()) > 1e-9 * scale:
        return "is not symmetric (a covariance must be)"
    try:
        np.linalg.cholesky(P)
    except np.linalg.LinAlgError:
        return "is not positive definite (a covariance must be)"
    return None


def parameter_problems(critic_kind: int, arrays: dict[str, np.ndarray]) -> list[tuple[str, str]]:
    """The ``(name, problem)`` pairs of the arrays of an agent with ``critic_kind`` ([] if none).

    ``arrays`` holds the agent's parameters by name (``w``, ``v``, ``P``,
    ``p_diag``, ...; see ``get_parameters``), as they would be after the change.
    """
    problems = [(name, "holds NaN or infinite values") for name, array in arrays.items()
                if not np.isfinite(array).all()]
    if problems:
        return problems
    kind = CriticKind(critic_kind)
    # KAC's P and fixed-point KAC's are symmetric positive definite; RLS-TD's P is not symmetric in general
    if kind in (CriticKind.KALMAN, CriticKind.FIXED_POINT_KALMAN) and "P" in arrays:
        problem = covariance_problem(arrays["P"])
        if problem is not None:
            problems.append(("P", problem))
    elif kind.diagonal_covariance and "p_diag" in arrays and np.any(arrays["p_diag"] < 0):
        problems.append(("p_diag", "holds a negative variance"))
    return problems
