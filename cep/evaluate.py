"""Monte-Carlo evaluation on a paired seed bank: episode k starts from ``reset(seed=seed + k)`` for every agent.

    python -m cep.evaluate model=outputs/.../<run>               # a trained SR2L run
    python -m cep.evaluate agent=iac model=outputs/.../<run>     # an IAC run (the name labels the results)
    python -m cep.evaluate agent=pfm pursuers=50 ratios=v1_r1      # the planner in a Table 1 cell
    python -m cep.evaluate model=<run> arena=star eval.episodes=1000

Any arena, pursuer count and ratios can be set; ``env.*`` (the observation and reward model)
comes from the run's own config, so the policy sees what it was trained on. The actor acts alone
(deterministic, no scaffold).
Episodes run in lockstep batches so a neural policy makes one batched forward pass per step. The
output folder gets ``evaluation.json`` (rates with 95% Wilson intervals, mean escape time, mean
reward per step) and ``episodes.csv`` (one row per seed). A folder that already holds
``evaluation.json`` is skipped, so a re-run sweep only computes the missing cells.
"""

from __future__ import annotations

import json
import logging
import math
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Callable, Protocol, Sequence

import gymnasium as gym
import numpy as np

import cep
from cep.config import Config, ConfigError, load_run_config
from cep.env import ConfinementEscapeEnv
from cep.planner import PotentialField
from cep.records import write_rows

log = logging.getLogger("cep.evaluate")
RESULT_FILE = "evaluation.json"


class Policy(Protocol):
    """Maps a batch of observations (and the envs, for what the evader senses) to a batch of actions."""

    def __call__(self, obs: np.ndarray, envs: Sequence[gym.Env]) -> np.ndarray: ...


def planner_policy(planner: PotentialField) -> Policy:
    return lambda obs, envs: np.stack([planner.action(env.unwrapped.sensed) for env in envs])


def sb3_policy(model) -> Policy:
    """The actor alone, deterministic (no scaffold at evaluation time)."""
    return lambda obs, envs: model.predict(obs, deterministic=True)[0]


@dataclass(frozen=True)
class Episode:
    seed: int
    steps: int
    escaped: bool
    captured: bool
    timed_out: bool
    total_reward: float

    @property
    def reward_per_step(self) -> float:
        return self.total_reward / self.steps


def run_episodes(env_kwargs: dict, policy: Policy, seeds: Sequence[int], batch: int = 64,
                 progress: Callable[[int], None] | None = None) -> list[Episode]:
    """Play one episode per seed (in seed order in the result), ``batch`` envs at a time."""
    envs = [gym.make(cep.ENV_ID, **env_kwargs) for _ in range(min(batch, len(seeds)))]
    obs = np.zeros((len(envs),) + envs[0].observation_space.shape, dtype=np.float32)
    results: dict[int, Episode] = {}
    queue = list(enumerate(seeds))
    slot_job: list[tuple[int, int] | None] = [None] * len(envs)
    totals = np.zeros(len(envs))
    steps = np.zeros(len(envs), dtype=int)

    def start(slot: int) -> None:
        if not queue:
            slot_job[slot] = None
            return
        k, seed = queue.pop(0)
        slot_job[slot] = (k, int(seed))
        obs[slot], _ = envs[slot].reset(seed=int(seed))
        totals[slot], steps[slot] = 0.0, 0

    for slot in range(len(envs)):
        start(slot)
    while any(job is not None for job in slot_job):
        live = [s for s, job in enumerate(slot_job) if job is not None]
        actions = policy(obs[live], [envs[s] for s in live])
        for s, action in zip(live, actions):
            obs[s], reward, terminated, truncated, info = envs[s].step(action)
            totals[s] += reward
            steps[s] += 1
            if terminated or truncated:
                k, seed = slot_job[s]
                results[k] = Episode(seed, int(steps[s]), info["is_success"], info["captured"], info["timed_out"],
                                     float(totals[s]))
                if progress:
                    progress(1)
                start(s)
    for env in envs:
        env.close()
    return [results[k] for k in range(len(seeds))]


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95% Wilson score interval of a proportion (sensible at 0% and 100%, unlike the normal one)."""
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def summarise(episodes: Sequence[Episode]) -> dict:
    """Escape / capture / time-out rates with 95% intervals, mean escape time (steps), mean reward per step."""
    n = len(episodes)
    out: dict = {"episodes": n}
    for name, flag in (("escape", "escaped"), ("capture", "captured"), ("timeout", "timed_out")):
        k = sum(getattr(e, flag) for e in episodes)
        lo, hi = wilson_interval(k, n)
        out[f"{name}_rate"] = k / n
        out[f"{name}_rate_ci95"] = [lo, hi]
    escape_steps = [e.steps for e in episodes if e.escaped]
    out["mean_escape_steps"] = float(np.mean(escape_steps)) if escape_steps else None
    out["std_escape_steps"] = float(np.std(escape_steps)) if escape_steps else None
    out["mean_reward_per_step"] = float(np.mean([e.reward_per_step for e in episodes]))
    out["mean_episode_steps"] = float(np.mean([e.steps for e in episodes]))
    return out


def seed_bank(base: int, n: int) -> list[int]:
    return list(range(base, base + n))


def check_environment(cfg: Config) -> dict:
    """Build the env once at start-up so a bad arena or parameter fails before any work (ConfigError)."""
    kwargs = cfg.env_kwargs()
    try:
        ConfinementEscapeEnv(**kwargs).reset(seed=0)  # reset too: e.g. a start region leaving no room for pursuers
    except ValueError as err:
        raise ConfigError(f"environment: {err}") from None
    return kwargs


def load_policy(cfg: Config) -> tuple[Policy, dict, Config]:
    """The policy to evaluate, a description of it, and the config to evaluate it in.

    ``model=<run>``: its actor, in the command line's arena, pursuers and ratios but with the run's
    own ``env.*``; agent=pfm: the planner.
    """
    if cfg.model is None:
        if cfg.agent.name != "pfm":
            raise ConfigError(f"agent={cfg.agent.name!r} needs model=<a trained run folder or model.zip>")
        planner = cfg.agent.planner.build()
        return planner_policy(planner), {"agent": "pfm", "k_p": planner.k_p, "k_b": planner.k_b}, cfg
    path = Path(cfg.model)
    zip_path = path / "model.zip" if path.is_dir() else path
    if not zip_path.is_file():
        raise ConfigError(f"model={cfg.model!r}: no model.zip there")
    run = load_run_config(zip_path.parent)
    if run.agent.name != cfg.agent.name:
        raise ConfigError(f"model={cfg.model!r} was trained as agent={run.agent.name}; evaluate it with "
                          f"agent={run.agent.name} (the name labels the results)")
    from stable_baselines3 import SAC

    model = SAC.load(zip_path, device=cfg.device)
    return sb3_policy(model), {"agent": run.agent.name, "model": str(zip_path)}, replace(cfg, env=run.env)


def evaluate(cfg: Config, out_dir: str | Path) -> dict:
    """Evaluate into ``out_dir`` (skipped when its ``evaluation.json`` exists); returns the result."""
    import torch

    out_dir = Path(out_dir)
    done = out_dir / RESULT_FILE
    if done.is_file():
        log.info("%s exists: cell already evaluated, skipping", done)
        return json.loads(done.read_text())
    torch.set_num_threads(cfg.torch_threads)
    policy, described, cfg = load_policy(cfg)
    env_kwargs = check_environment(cfg)
    start = time.perf_counter()
    episodes = run_episodes(env_kwargs, policy, seed_bank(cfg.eval.seed, cfg.eval.episodes), cfg.eval.batch)
    result = {**described, "cell": {"pursuers": cfg.pursuers, "speed_ratio": cfg.speed_ratio,
                                    "sensing_ratio": cfg.sensing_ratio, "arena": cfg.arena.spec()},
              "seed_bank": {"first_seed": cfg.eval.seed, "episodes": cfg.eval.episodes},
              "metrics": summarise(episodes), "wall_s": round(time.perf_counter() - start, 2), "env": env_kwargs}
    out_dir.mkdir(parents=True, exist_ok=True)
    write_rows([asdict(e) for e in episodes], out_dir / "episodes.csv")
    tmp = out_dir / (RESULT_FILE + ".tmp")
    tmp.write_text(json.dumps(result, indent=2))
    tmp.replace(done)  # written last and atomically: its presence means the cell is complete
    m = result["metrics"]
    log.info("%s, %d pursuers, V'=%g, R'=%g: escape %.3f [%.3f, %.3f], capture %.3f, time-out %.3f; "
             "escape time %s steps (%d episodes, %.1f s)", result["agent"], cfg.pursuers, cfg.speed_ratio,
             cfg.sensing_ratio, m["escape_rate"], *m["escape_rate_ci95"], m["capture_rate"], m["timeout_rate"],
             None if m["mean_escape_steps"] is None else round(m["mean_escape_steps"], 1), m["episodes"],
             result["wall_s"])
    return result


def _hydra_main():
    import hydra
    from hydra.core.hydra_config import HydraConfig

    from cep.config import exit_with_config_error, register_configs, to_config

    register_configs()

    @hydra.main(config_path="../conf", config_name="config", version_base="1.3")
    def main(cfg) -> float:
        try:
            result = evaluate(to_config(cfg), HydraConfig.get().runtime.output_dir)
        except ConfigError as err:
            exit_with_config_error(err)
        return result["metrics"]["escape_rate"]

    main()


if __name__ == "__main__":
    _hydra_main()
