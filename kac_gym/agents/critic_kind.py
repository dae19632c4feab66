"""The critic kinds of the three agents: which critic update a step runs, and which arrays it keeps."""

from __future__ import annotations

import enum


class CriticKind(enum.IntEnum):
    """The critic update of an agent (``agent.critic_kind``).

    The values are compile-time constants of the compiled step body and of
    the fused loop (one specialization per kind); compiled code compares
    them with module-level aliases, not attribute lookups, so that numba can
    prune the other kinds' branches before typing.
    """

    KALMAN = 0                  #: KAC, eq. (4)-(9), full P
    DIAGONAL_KALMAN = 1         #: KAC with only diag(P)
    RLS_TD = 2                  #: Fast-AHC's RLS-TD(lambda), full P
    TD = 3                      #: AC's TD(lambda)
    KALMAN_LAMBDA = 4           #: KAC(lambda), full P
    DIAGONAL_KALMAN_LAMBDA = 5  #: KAC(lambda) with only diag(P)
    RESIDUAL_TD = 6             #: residual-gradient TD(lambda) (AC ``objective="residual"``)
    FIXED_POINT_KALMAN = 7      #: KAC ``objective="fixed_point"``, full P (Choi & Van Roy's filter, traced)
    DIAGONAL_FIXED_POINT_KALMAN = 8  #: KAC ``objective="fixed_point"`` with only diag(P)

    @classmethod
    def of(cls, value) -> "CriticKind":
        """``CriticKind(value)``, or ``ValueError("unknown critic kind ...")``."""
        try:
            return cls(value)
        except ValueError:
            raise ValueError(f"unknown critic kind {value!r}; one of {[k.name for k in cls]}") from None

    @property
    def has_trace(self) -> bool:
        """Whether the critic keeps an eligibility trace (``agent.trace``, reset at every trial)."""
        return self not in (CriticKind.KALMAN, CriticKind.DIAGONAL_KALMAN)

    @property
    def full_covariance(self) -> bool:
        """Whether the critic keeps an N x N matrix ``P`` (KAC's covariance, RLS-TD's inverse correlation)."""
        return self in (CriticKind.KALMAN, CriticKind.RLS_TD, CriticKind.KALMAN_LAMBDA,
                        CriticKind.FIXED_POINT_KALMAN)

    @property
    def diagonal_covariance(self) -> bool:
        """Whether the critic keeps only diag(P) (``agent.p_diag``)."""
        return self in (CriticKind.DIAGONAL_KALMAN, CriticKind.DIAGONAL_KALMAN_LAMBDA,
                        CriticKind.DIAGONAL_FIXED_POINT_KALMAN)

    @property
    def padded_rows(self) -> bool:
        """Whether the fused loop pads P's rows to a multiple of 8 (the kernels that sweep whole rows of P)."""
        return self in (CriticKind.KALMAN, CriticKind.RLS_TD, CriticKind.FIXED_POINT_KALMAN)

    @property
    def label(self) -> str:
        """Lower-case name, used in the names of the compiled specializations (``kalman``, ``rls_td``, ...)."""
        return self.name.lower()
