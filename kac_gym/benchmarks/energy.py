"""``kac-bench energy``: the unforced acrobot's total energy over one trial, per integrator.

Explains what the integrator does to the swing-up task (REPLICATION.md): the
exact dynamics conserve ``E = T + V`` (:mod:`kac_gym.envs.acrobot_energy`)
when no torque acts; explicit Euler (``euler4``) adds energy at every
sub-step until the acrobot swings over the top by itself, RK4 removes a
little, semi-implicit Euler (``semi_euler4``) keeps the error bounded.
Writes ``energy.csv`` (one column per integrator, joules) and the plot
``energy.png`` / ``.svg``.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import pandas as pd

from kac_gym.atomic_write import write_frame_atomic
from kac_gym.envs.acrobot_dynamics import INTEGRATOR_MODES, make_acrobot_params
from kac_gym.envs.acrobot_energy import acrobot_energy, unforced_energy

log = logging.getLogger("kac_bench")


def energy_table(theta1: float, steps: int) -> pd.DataFrame:
    """Energy after each 0.2 s step from ``[theta1, 0, 0, 0]`` at rest, one column per integrator."""
    start = (theta1, 0.0, 0.0, 0.0)
    frame = pd.DataFrame({"step": range(steps + 1)})
    frame["time_s"] = frame["step"] * 0.2
    for name in INTEGRATOR_MODES:
        frame[name] = unforced_energy(name, start, steps)
    return frame


def run_energy_check(theta1: float, steps: int, out: Path, plots: bool = True) -> list[Path]:
    """Write ``energy.csv`` (and the plot) to ``out``; return the files written."""
    frame = energy_table(theta1, steps)
    path = out / "energy.csv"
    write_frame_atomic(path, frame, if_changed=True)
    files = [path]
    params = make_acrobot_params()
    upright = acrobot_energy((math.pi, 0.0, 0.0, 0.0), params)
    for name in INTEGRATOR_MODES:
        e = frame[name]
        log.info(f"{name:>12}: E(0) = {e.iloc[0]:.3f} J, E(end) = {e.iloc[-1]:.3f} J, "
                 f"max {e.max():.3f} J (upright at rest: {upright:.1f} J)")
    if plots:
        from kac_gym.benchmarks.plots import pyplot, save

        plt = pyplot()
        fig, ax = plt.subplots(figsize=(7, 4))
        for name in INTEGRATOR_MODES:
            ax.plot(frame["time_s"], frame[name], label=name)
        ax.axhline(upright, color="k", lw=0.8, ls="--", label="upright, at rest")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("total energy E = T + V (J)")
        ax.set_title(f"Unforced acrobot from theta1 = {theta1} rad, at rest")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
        files += save(fig, out, "energy")
        plt.close(fig)
    return files


def energy_command(args) -> None:
    """``kac-bench energy``: check the options, write the table and the plot."""
    from kac_gym.benchmarks.option_checks import UsageError, prepare_out_dir, require_positive
    from kac_gym.benchmarks.plots import MatplotlibMissing

    require_positive(steps=args.steps)
    if not (math.isfinite(args.theta1) and abs(args.theta1) <= math.pi):
        raise UsageError(f"--theta1 must be a finite angle in [-pi, pi], got {args.theta1}")
    out = prepare_out_dir(args.out)
    try:
        files = run_energy_check(args.theta1, args.steps, out, plots=not args.no_plots)
    except MatplotlibMissing as exc:
        raise UsageError(str(exc)) from exc
    for path in files:
        log.info(f"wrote {path}")
