"""The paper's figures regenerated from our runs: Fig. 3 (escape sequence), Fig. 4 (LIDAR, boundary and
state against the ray angle), Fig. 6 (mean escape time and reward per 100 episodes), and an escape GIF.
Fig. 5 (convergence) is :func:`cep.plots.band_plot`, driven by ``scripts/convergence.py``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Sequence

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cep  # noqa: E402
from cep.render import write_gif  # noqa: E402
from cep.reward import boundary_levels, lidar_levels, state, time_factor  # noqa: E402


def record_episode(env_kwargs: dict, act: Callable, seed: int, snapshot_steps: Sequence[int] = ()) -> dict:
    """Play one episode; keep every frame, and the sensor readings at ``snapshot_steps`` (for Fig. 4)."""
    from cep.rollout import play

    env = gym.make(cep.ENV_ID, render_mode="rgb_array", **env_kwargs)
    inner = env.unwrapped
    snapshots = {}

    def snapshot(obs: np.ndarray) -> None:
        if inner.t in snapshot_steps:
            snapshots[inner.t] = sensor_snapshot(inner, obs)

    result = play(env, lambda obs: act(obs, inner), seed, before_step=snapshot)
    return {"frames": result["frames"], "snapshots": snapshots, "info": result["info"], "steps": inner.t}


def sensor_snapshot(inner, obs: np.ndarray) -> dict:
    """D_l, D_b and the state s for each ray angle, computed from the env's sensors with its equations."""
    b = inner.boundary.ranges(inner._evader_pos, None if inner.ray_frame == "world" else inner.ray_dirs)
    d_l = lidar_levels(inner.lidar, inner.evader_sensing_radius, inner.k_s)
    d_b = boundary_levels(b, inner.max_boundary_distance, inner.k_s)
    s = state(d_l, d_b, time_factor(inner.t, inner.t_max), inner.lidar_weight, inner.boundary_weight)
    angles = np.degrees(np.arctan2(inner.ray_dirs[:, 1], inner.ray_dirs[:, 0])) % 360
    order = np.argsort(angles)
    assert np.allclose(s, obs, atol=1e-6)  # the figure shows exactly what the agent saw
    return {"angle_deg": angles[order], "D_l": d_l[order], "D_b": d_b[order], "state": s[order], "t": inner.t}


def escape_sequence(frames: list[np.ndarray], steps: Sequence[int], path: str | Path, title: str) -> Path:
    """Fig. 3: three frames of one episode side by side."""
    fig, axes = plt.subplots(1, len(steps), figsize=(4.2 * len(steps), 4.4))
    for ax, t in zip(np.atleast_1d(axes), steps):
        ax.imshow(frames[min(t, len(frames) - 1)])
        ax.set_title(f"time step = {min(t, len(frames) - 1)}")
        ax.axis("off")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def sensor_figure(snapshot: dict, path: str | Path) -> Path:
    """Fig. 4: the LIDAR levels D_l, boundary levels D_b and the state s against the ray angle."""
    fig, axes = plt.subplots(3, 1, figsize=(7, 6.5), sharex=True)
    for ax, key, label, colour in zip(axes, ("D_l", "D_b", "state"),
                                      ("LIDAR  D_l = K_s z / R_e", "boundary  D_b = K_s (1 - b / R_b)",
                                       "state  s = t_f (W_l D_l + W_b D_b) / (W_l + W_b)"), ("C0", "C1", "C2")):
        ax.plot(snapshot["angle_deg"], snapshot[key], color=colour, marker=".", ms=3)
        ax.set_ylabel(key)
        ax.set_title(label, fontsize=9)
    axes[-1].set_xlabel("ray angle (deg, counter-clockwise from +x)")
    fig.suptitle(f"Sensor data at t = {snapshot['t']}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def per_block(episodes: list[dict], block: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Mean escape time (escaped episodes) and mean reward per step, per block of ``block`` episodes."""
    times, rewards = [], []
    for k in range(0, len(episodes) - block + 1, block):
        chunk = episodes[k:k + block]
        esc = [e["steps"] for e in chunk if e["escaped"]]
        times.append(np.mean(esc) if esc else np.nan)
        rewards.append(np.mean([e["total_reward"] / e["steps"] for e in chunk]))
    return np.array(times), np.array(rewards)


def monte_carlo_figure(runs: dict[str, list[dict]], path: str | Path, block: int = 100) -> Path:
    """Fig. 6: mean escape time and mean reward per step, per block of 100 Monte-Carlo episodes."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for k, (name, episodes) in enumerate(runs.items()):
        times, rewards = per_block(episodes, block)
        x = np.arange(1, len(times) + 1)
        axes[0].plot(x, times, marker="o", color=f"C{k}", label=f"{name} (mean {np.nanmean(times):.1f})")
        axes[1].plot(x, rewards, marker="o", color=f"C{k}", label=f"{name} (mean {np.mean(rewards):.3f})")
    axes[0].set_ylabel("mean escape time (steps)")
    axes[1].set_ylabel("mean reward per step")
    for ax in axes:
        ax.set_xlabel(f"block of {block} episodes")
        ax.legend()
    fig.suptitle("Monte-Carlo evaluation in the default environment (paired seed bank)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def escape_gif(frames: list[np.ndarray], path: str | Path, fps: int = 10) -> Path:
    return write_gif(frames, path, fps)

