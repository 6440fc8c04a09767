"""The paper's figures regenerated from our runs: Fig. 3 (escape sequence), Fig. 4 (LIDAR, boundary and
state against the ray angle), Fig. 6 (mean escape time and reward per 100 episodes), and an escape GIF.
Fig. 5 (convergence) is :func:`cep.analysis.plots.band_plot`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from cep.agents.policies import Policy
from cep.runs.records import save_figure
from cep.runs.episodes import Episode, run_episodes
from cep.sim.env import ConfinementEscapeEnv
from cep.sim.render import write_gif  # noqa: E402


def record_episode(env_kwargs: dict, policy: Policy, seed: int, snapshot_steps: Sequence[int] = ()) -> dict:
    """Play one episode; keep every frame, and the sensor readings at ``snapshot_steps`` (for Fig. 4)."""
    frames, snapshots = [], {}

    def observe(k: int, env: ConfinementEscapeEnv, obs: np.ndarray) -> None:
        frames.append(env.render())
        if env.t in snapshot_steps:
            snapshots[env.t] = sensor_snapshot(env, obs)

    episode, = run_episodes({**env_kwargs, "render_mode": "rgb_array"}, policy, [seed], batch=1, observe=observe)
    return {"frames": frames, "snapshots": snapshots, "episode": episode}


def sensor_snapshot(env: ConfinementEscapeEnv, obs: np.ndarray) -> dict:
    """D_l, D_b and the state s the agent saw, for each ray angle (sorted), read from the env."""
    directions = env.ray_directions
    angles = np.degrees(np.arctan2(directions[:, 1], directions[:, 0])) % 360
    order = np.argsort(angles)
    return {"angle_deg": angles[order], "D_l": env.lidar_levels[order], "D_b": env.boundary_levels[order],
            "state": np.asarray(obs, dtype=float)[order], "t": env.t}


def escape_sequence(frames: list[np.ndarray], steps: Sequence[int], path: str | Path, title: str) -> Path:
    """Fig. 3: three frames of one episode side by side."""
    fig = Figure(figsize=(4.2 * len(steps), 4.4))
    axes = fig.subplots(1, len(steps))
    for ax, t in zip(np.atleast_1d(axes), steps):
        ax.imshow(frames[min(t, len(frames) - 1)])
        ax.set_title(f"time step = {min(t, len(frames) - 1)}")
        ax.axis("off")
    fig.suptitle(title)
    return save_figure(fig, path)


def sensor_figure(snapshot: dict, path: str | Path) -> Path:
    """Fig. 4: the LIDAR levels D_l, boundary levels D_b and the state s against the ray angle."""
    fig = Figure(figsize=(7, 6.5))
    axes = fig.subplots(3, 1, sharex=True)
    for ax, key, label, colour in zip(axes, ("D_l", "D_b", "state"),
                                      ("LIDAR  D_l = K_s z / R_e", "boundary  D_b = K_s (1 - b / R_b)",
                                       "state  s = t_f (W_l D_l + W_b D_b) / (W_l + W_b)"), ("C0", "C1", "C2")):
        ax.plot(snapshot["angle_deg"], snapshot[key], color=colour, marker=".", ms=3)
        ax.set_ylabel(key)
        ax.set_title(label, fontsize=9)
    axes[-1].set_xlabel("ray angle (deg, counter-clockwise from +x)")
    fig.suptitle(f"Sensor data at t = {snapshot['t']}")
    return save_figure(fig, path)


def episode_figures(env_kwargs: dict, policy: Policy, out: Path, seed: int, title: str,
                    snapshot_step: int = 25, max_tries: int = 50) -> dict:
    """Fig. 3, Fig. 4 and the GIF from the first escaping episode of the seed bank from ``seed`` on that lasts
    past ``snapshot_step``."""
    for k in range(max_tries):
        recorded = record_episode(env_kwargs, policy, seed + k, snapshot_steps=(snapshot_step,))
        if recorded["episode"].escaped and snapshot_step in recorded["snapshots"]:
            break
    else:
        raise RuntimeError(f"no escape lasting {snapshot_step}+ steps in seeds {seed}..{seed + max_tries - 1}: "
                           "no Fig. 3 / 4 to draw")
    steps = recorded["episode"].steps
    escape_sequence(recorded["frames"], (snapshot_step, 2 * snapshot_step, steps), out / "fig3_escape_sequence.png",
                    f"{title}, seed {seed + k}: escaped after {steps} steps")
    sensor_figure(recorded["snapshots"][snapshot_step], out / "fig4_sensors.png")
    write_gif(recorded["frames"], out / "escape.gif")
    return {"seed": seed + k, "steps": steps, "escaped": True}


def per_block(episodes: Sequence[Episode], block: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Mean escape time (escaped episodes) and mean reward per step, per block of ``block`` episodes."""
    times, rewards = [], []
    for k in range(0, len(episodes) - block + 1, block):
        chunk = episodes[k:k + block]
        esc = [e.steps for e in chunk if e.escaped]
        times.append(np.mean(esc) if esc else np.nan)
        rewards.append(np.mean([e.reward_per_step for e in chunk]))
    return np.array(times), np.array(rewards)


def monte_carlo_figure(runs: dict[str, Sequence[Episode]], path: str | Path, block: int = 100) -> Path:
    """Fig. 6: mean escape time and mean reward per step, per block of 100 Monte-Carlo episodes."""
    fig = Figure(figsize=(11, 4))
    axes = fig.subplots(1, 2)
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
    return save_figure(fig, path)
