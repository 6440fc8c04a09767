"""Curves across seeds (paper Fig. 5): the mean and the min-max band of each method's smoothed curve.

A single run's own training curve is :mod:`cep.runs.curve`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from cep.runs.records import save_figure
from cep.runs.stats import moving_average


def band_plot(curves: dict[str, list[np.ndarray]], path: str | Path, ylabel: str, title: str,
              window: int = 20, markers: dict[str, float] | None = None, x_every: int = 1) -> Path:
    """Mean and min-max band across seeds of each method's smoothed curve (paper Fig. 5); point k of a
    curve is training episode ``k * x_every`` (1 for per-episode curves, the interval for evaluations)."""
    fig = Figure(figsize=(7, 4))
    ax = fig.subplots()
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
    return save_figure(fig, path)
