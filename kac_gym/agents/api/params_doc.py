"""The ``:param:`` lines of the agents' common arguments, written once for the three class docstrings.

``KACAgent``, ``FastAHCAgent`` and ``ACAgent`` take ``env``, their own
hyperparameters, then the common arguments of ``BaseAgent.__init__`` (as
``**kwargs``). Each class docstring documents its own arguments in SB3's
``:param name:`` style between the lines ``{env_param}`` and
``{common_params}``, which :func:`document_common_params` replaces by
:data:`ENV_PARAM` and :data:`COMMON_PARAMS`, so ``help(KACAgent)`` lists
every argument in signature order (a test checks the order against the
signatures).
"""

from __future__ import annotations

#: the common arguments, in the order of ``BaseAgent.__init__`` (``env`` excluded)
COMMON_PARAMS = """\
:param n_tilings: C, tilings of both CMACs (None: the env's preset, as for every argument
    below that defaults to None; see :mod:`kac_gym.agents.api.presets`)
:param n_partitions: M, partitions per input
:param actor_cells: N of the actor's CMAC (with ``hashing="none"``: ignored, it is C (M+1)^n)
:param critic_cells: N of the critic's CMAC (likewise)
:param hashing: CMAC address mode, ``"paper"``, ``"mixed_radix"``, ``"hash"`` or ``"none"``
    (:mod:`kac_gym.agents.kernels.cmac`)
:param tilings: ``"uniform"`` or ``"asymmetric"`` tiling offsets
:param obs_low: lower CMAC input bounds, one per observation dimension (None: the preset's or the
    env's entry of ``kac_gym/hyperparams/<algo>.toml``, else the observation space's)
:param obs_high: upper CMAC input bounds
:param obs_range: None (the ranges above: given, else the env's preset or entry of
    ``kac_gym/hyperparams``, else the observation space's) or ``"warmup"``: estimated from
    10000 random-policy steps, seeded by ``seed`` (:mod:`kac_gym.hyperparams.obs_ranges`)
:param alpha: actor learning rate (eq. 13)
:param k1: exploration scale (eq. 12)
:param k2: exploration slope (eq. 12)
:param gamma: discount factor, in (0, 1]
:param sigma_reading: ``"std"`` (sigma of eq. 12 is the noise's standard deviation) or
    ``"variance"`` (its variance)
:param action_scale: the env's normalized action is ``action_scale * a'`` (1.0: the actor works
    in [-1, 1] units; 0.1 on the cart-pole: in Newtons, the paper's units)
:param seed: seeds the agent's Generator and the env's first reset
:param verbose: 0 silent, 1 print the log of ``learn`` at every dump
:param tensorboard_log: folder of TensorBoard runs (SB3's logger; needs the ``sb3`` and
    ``tensorboard`` extras), or None
:param preset: ``"default"`` (the env's documented best reading: on the acrobot the tile-coded
    reading of ``benchmarks/REPLICATION.md``) or ``"paper"`` (Table I and section IV as printed;
    the paper's two envs only), see :mod:`kac_gym.agents.api.presets`"""

#: the ``env`` argument, the first of every agent
ENV_PARAM = """\
:param env: the env to learn on: a Gymnasium env, an env id (made with ``gymnasium.make``) or an
    SB3 ``DummyVecEnv`` of one env; a 1-D Box observation space and a bounded Box action space
    of shape (D,), D <= 64 (D > 1: one actor weight row per dimension,
    :mod:`kac_gym.agents.loops.vector_step`). SB3's form with the policy first, ``("CMACPolicy", env)``, is accepted too
    (the one policy; :mod:`kac_gym.agents.api.sb3_signature`)"""


def document_common_params(cls):
    """Class decorator: replace the ``{env_param}`` and ``{common_params}`` lines of ``cls.__doc__``.

    By :data:`ENV_PARAM` and :data:`COMMON_PARAMS`, indented as the
    placeholder line is; a docstring without them is an error.
    """
    text = {"{env_param}": ENV_PARAM, "{common_params}": COMMON_PARAMS}
    lines = cls.__doc__.splitlines()
    found = set()
    out = []
    for line in lines:
        key = line.strip()
        if key in text:
            indent = line[: len(line) - len(line.lstrip())]
            out += [indent + part for part in text[key].splitlines()]
            found.add(key)
        else:
            out.append(line)
    if found != set(text):
        raise ValueError(f"{cls.__name__}'s docstring lacks the line(s) {sorted(set(text) - found)}")
    cls.__doc__ = "\n".join(out)
    return cls
