"""Frames in the look of the paper's Fig. 3, and episode GIFs; matplotlib's Agg canvas + imageio, no display.

Pursuers are red discs with their sensing circles (solid red when chasing), the evader green with
its path, its LIDAR range dashed and the LIDAR's hits on pursuers as blue points.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Iterable

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle

if TYPE_CHECKING:
    from cep.sim.env import ConfinementEscapeEnv


def draw_frame(env: "ConfinementEscapeEnv", size_px: int = 480, ax=None) -> np.ndarray | None:
    """An RGB array ``(size_px, size_px, 3)`` of the env's current state; draws into ``ax`` if given."""
    own = ax is None
    if own:
        # matplotlib's object API on its Agg canvas: no pyplot, so no backend is chosen for the user's process
        fig = Figure(figsize=(size_px / 100, size_px / 100), dpi=100)
        FigureCanvasAgg(fig)
        ax = fig.add_axes([0, 0, 1, 1])
    arena = env.arena
    x, y = arena.polygon.exterior.xy
    ax.fill(x, y, color="#f4f4f4", zorder=0)
    ax.plot(x, y, color="black", lw=1.5, zorder=1)
    sx, sy = arena.start.exterior.xy
    ax.plot(sx, sy, color="grey", lw=0.8, ls=":", zorder=1)

    p, e, chasing = env.pursuer_positions, env.evader_position, env.chasing
    ax.add_collection(PatchCollection([Circle(c, r) for c, r in zip(p, env.sensing_radii)],
                                      facecolor="none", edgecolor=np.where(chasing, "red", "#e8a0a0"),
                                      linewidth=0.7, zorder=2))
    ax.add_collection(PatchCollection([Circle(c, env.pursuer_radius) for c in p], facecolor="red",
                                      edgecolor="darkred", linewidth=0.5, zorder=3))
    path = np.asarray(env.evader_path)
    ax.plot(path[:, 0], path[:, 1], color="green", lw=1.5, zorder=4)
    ax.add_patch(Circle(e, env.evader_sensing_radius, fill=False, ls="--", ec="royalblue", lw=0.8, zorder=4))
    lidar = env.lidar_ranges
    hit = lidar < env.evader_sensing_radius
    if hit.any():
        pts = e + env.ray_directions[hit] * lidar[hit, None]
        ax.scatter(pts[:, 0], pts[:, 1], s=6, color="blue", zorder=5)
    ax.scatter([e[0]], [e[1]], s=30, color="green", edgecolor="black", zorder=6)
    x0, y0, x1, y1 = arena.polygon.bounds
    pad = 0.05 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.text(0.02, 0.98, f"t = {env.t}", transform=ax.transAxes, va="top", fontsize=9)
    if not own:
        return None
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def write_gif(frames: Iterable[np.ndarray], path: str | Path, fps: int = 10) -> Path:
    """Write RGB frames as a looping GIF; returns the path."""
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(path, list(frames), duration=1000 / fps, loop=0)
    return path
