"""The training curve of a run folder (``training_curve.png``): reward per step and outcome rates per episode."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from cep.runs.records import save_figure
from cep.runs.stats import moving_average


def training_curve(rows: Sequence[dict], path: str | Path, title: str, window: int = 20) -> Path:
    """Reward per step and outcome rates per training episode (rows of ``episodes.csv``)."""
    ep = np.array([r["episode"] for r in rows])
    reward = np.array([r["reward_per_step"] for r in rows])
    fig = Figure(figsize=(7, 6))
    axes = fig.subplots(2, 1, sharex=True)
    axes[0].plot(ep, reward, color="0.75", lw=0.8, label="episode")
    axes[0].plot(ep, moving_average(reward, window), color="C0", lw=2, label=f"mean of last {window}")
    axes[0].set_ylabel("reward per step")
    axes[0].legend(loc="lower right")
    axes[0].set_title(title)
    for key, colour, label in (("escaped", "C2", "escape"), ("captured", "C3", "capture"),
                               ("timed_out", "C7", "time-out")):
        axes[1].plot(ep, moving_average([float(r[key]) for r in rows], window), color=colour,
                     label=f"{label} (last {window})")
    if "takeover_rate" in rows[0]:
        axes[1].plot(ep, [r["takeover_rate"] for r in rows], color="C1", ls="--", lw=0.8,
                     label="planner take-over (per episode)")
    axes[1].set_ylim(-0.02, 1.02)
    axes[1].set_ylabel("rate")
    axes[1].set_xlabel("training episode")
    axes[1].legend(loc="center right")
    return save_figure(fig, path)
