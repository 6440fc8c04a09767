"""Plots people would rather look at than read: training curves (paper Fig. 5) and their bands across seeds."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def moving_average(x: Sequence[float], window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` values (shorter at the start), same length as ``x``."""
    x = np.asarray(x, dtype=float)
    c = np.cumsum(np.insert(x, 0, 0.0))
    idx = np.arange(1, len(x) + 1)
    lo = np.maximum(idx - window, 0)
    return (c[idx] - c[lo]) / (idx - lo)


def training_curve(rows: Sequence[dict], path: str | Path, title: str, window: int = 20) -> Path:
    """Reward per step and outcome rates per training episode (rows of ``episodes.csv``)."""
    ep = np.array([r["episode"] for r in rows])
    reward = np.array([r["reward_per_step"] for r in rows])
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    axes[0].plot(ep, reward, color="0.75", lw=0.8, label="episode")
    axes[0].plot(ep, moving_average(reward, window), color="C0", lw=2, label=f"mean of last {window}")
    axes[0].set_ylabel("reward per step")
    axes[0].legend(loc="lower right")
    axes[0].set_title(title)
    for key, colour, label in (("escaped", "C2", "escape"), ("captured", "C3", "capture"),
                               ("timed_out", "C7", "time-out")):
        axes[1].plot(ep, moving_average([float(r[key]) for r in rows], window), color=colour, label=label)
    if "takeover_rate" in rows[0]:
        axes[1].plot(ep, [r["takeover_rate"] for r in rows], color="C1", ls="--", label="planner take-over")
    axes[1].set_ylim(-0.02, 1.02)
    axes[1].set_ylabel(f"rate (last {window})")
    axes[1].set_xlabel("training episode")
    axes[1].legend(loc="center right")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def band_plot(curves: dict[str, list[np.ndarray]], path: str | Path, ylabel: str, title: str,
              window: int = 20, markers: dict[str, float] | None = None, x_every: int = 1) -> Path:
    """Mean and min-max band across seeds of each method's smoothed curve (paper Fig. 5); point k of a
    curve is training episode ``k * x_every`` (1 for per-episode curves, the interval for evaluations)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    for k, (name, runs) in enumerate(curves.items()):
        n = min(len(r) for r in runs)
        smooth = np.stack([moving_average(r[:n], window) for r in runs])
        x = np.arange(1, n + 1) * x_every
        ax.plot(x, smooth.mean(axis=0), color=f"C{k}", lw=2, label=f"{name} (mean of {len(runs)} seeds)")
        ax.fill_between(x, smooth.min(axis=0), smooth.max(axis=0), color=f"C{k}", alpha=0.25)
        if markers and markers.get(name) is not None:
            ax.axvline(markers[name], color=f"C{k}", ls=":", lw=1)
    ax.set_xlabel("training episode")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="lower right")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
