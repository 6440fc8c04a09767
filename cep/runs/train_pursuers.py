"""Pursuers that learn: one PPO policy (stable-baselines3) shared by every pursuer of :func:`cep.parallel_env`,
through SuperSuit's vector env of the agents (parameter sharing), against a fixed evader.

    python -m cep.train_pursuers                                        # against PFM, the default cell
    python -m cep.train_pursuers learn.evader_model=<SR2L run> speed_ratio=1 sensing_ratio=1 pursuers=50
    python -m cep.evaluate model=<SR2L run> pursuit=learned pursuit.model=<this run>   # an evader against them

The run folder holds ``config.yaml``, ``model.zip`` (the PPO policy, what :class:`cep.agents.learned_pursuit
.LearnedPursuit` plays), ``train.log`` and ``metrics.json``: the evader's escape rate on the evaluation bank against
the learned pursuers and, on the same episodes, against the paper's (:func:`cep.runs.evaluate.evaluate_policy`'s
schema each), and the training record.
"""

from __future__ import annotations

import logging
import time
from dataclasses import replace
from pathlib import Path

from cep.runs.command_line import hydra_entry
from cep.runs.pursuers_config import PursuersRun
from cep.runs.start_up import check_environment
from cep.runs.run_files import load_run_config, save_run_config
from cep.runs.evaluate import describe, evaluate_policy
from cep.runs.records import save_model, write_json

log = logging.getLogger("cep.train_pursuers")


def evader_policy(cfg: PursuersRun):
    """(the evader the pursuers learn against, the config of the env it plays in): the planner, or a trained run's
    policy in that run's own env.*"""
    from cep.agents.policies import PlannerPolicy, load_policy

    if cfg.learn.evader_model is None:
        return PlannerPolicy(cfg.build_planner()), cfg
    run = load_run_config(cfg.learn.evader_model)
    return load_policy(cfg.learn.evader_model, cfg.eval.policy, cfg.device), replace(cfg, env=run.env)


class _SeededVecEnv:
    """SuperSuit's SB3 vector env of the pursuers with ``seed()``: SB3 seeds the env it learns on, and the next reset
    then starts from that seed (SuperSuit's own vector env has no ``seed()``)."""

    def __new__(cls, venv):
        from supersuit.vector.sb3_vector_wrapper import SB3VecEnvWrapper

        class Seeded(SB3VecEnvWrapper):
            _pending = None

            def seed(self, seed=None):
                self._pending = seed
                return [seed]

            def reset(self, seed=None, options=None):
                seed, self._pending = (self._pending if seed is None else seed), None
                observations, self.reset_infos = self.venv.reset(seed=seed)
                return observations

        return Seeded(venv)


def pursuer_vec_env(cfg: PursuersRun, evader, env_kwargs: dict):
    """Every pursuer of ``learn.n_envs`` games as one SB3 vector env (one slot per pursuer and game)."""
    from cep.sim.extras import require
    from cep.sim.parallel import parallel_env

    ss = require("supersuit", "python -m cep.train_pursuers")

    learn = cfg.learn
    game = parallel_env(evader=evader, pursuer_rays=learn.pursuer_rays, closing_weight=learn.closing_weight,
                        capture_reward=learn.capture_reward, escape_penalty=learn.escape_penalty,
                        pursuit=learn.base, residual=learn.base is not None,
                        **{k: v for k, v in env_kwargs.items() if k != "pursuit"})
    return _SeededVecEnv(ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(game), learn.n_envs, num_cpus=0,
                                               base_class="gymnasium"))


def train_pursuers(cfg: PursuersRun, run_dir: str | Path) -> dict:
    """Train the pursuers in ``run_dir``, then evaluate the evader against them; returns and writes metrics.json."""
    import torch
    from stable_baselines3 import PPO

    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(cfg.torch_threads)
    evader, play = evader_policy(cfg)
    env_kwargs = check_environment(play)
    save_run_config(cfg, run_dir / "config.yaml")
    learn = cfg.learn
    model = PPO("MlpPolicy", pursuer_vec_env(cfg, evader, env_kwargs), learning_rate=learn.learning_rate,
                n_steps=learn.n_steps, batch_size=learn.batch_size, n_epochs=learn.n_epochs, gamma=learn.gamma,
                policy_kwargs={"net_arch": list(learn.net_arch), "log_std_init": learn.log_std_init}, seed=cfg.seed,
                device=cfg.device, verbose=0)
    start = time.perf_counter()
    model.learn(total_timesteps=learn.timesteps)
    wall = round(time.perf_counter() - start, 2)
    save_model(model, run_dir / "model.zip")
    learned = {"_target_": "cep.agents.learned_pursuit.LearnedPursuit", "model": str(run_dir / "model.zip"),
               "pursuer_rays": learn.pursuer_rays}
    results = {}
    for name, pursuit in (("against_learned", learned), ("against_paper", None)):
        kwargs = check_environment(replace(play, pursuit=pursuit))
        results[name], _ = evaluate_policy(evader, play, kwargs)
        log.info("%s: %s", name, describe(results[name]))
    metrics = {**results, "seed": cfg.seed, "train": {"timesteps": learn.timesteps, "wall_s": wall,
                                                      "pursuer_steps_per_s": round(learn.timesteps / wall, 1)}}
    write_json(metrics, run_dir / "metrics.json")
    return metrics


def main() -> None:
    hydra_entry("train_pursuers", lambda cfg, hydra_cfg: train_pursuers(cfg, hydra_cfg.runtime.output_dir)[
        "against_learned"]["metrics"]["escape_rate"])


if __name__ == "__main__":
    main()
