"""Training runs: IAC (SB3 SAC), SR2L, or the PFM planner alone, composed by Hydra (conf/train.yaml).

    python -m cep.train                                    # SR2L on the paper's default environment
    python -m cep.train agent=iac arena=circle pursuers=50 speed_ratio=1 sensing_ratio=2
    python -m cep.train agent=pfm                          # evaluate the planner (no training)
    python -m cep.train debug=smoke                        # a whole run in well under a minute
    python -m cep.train resume=outputs/2026-12-13/10-00-00_train_sr2l   # continue an interrupted run
    python -m cep.train -m hydra/launcher=joblib seed=0,1 agent=iac,sr2l debug=smoke

A run folder holds ``config.yaml``, ``model.zip``, ``checkpoints/`` (model, replay buffer,
progress), ``tb/`` (TensorBoard), ``episodes.csv``, ``training_curve.png`` and ``metrics.json``
(the final evaluation on the fixed seed bank, :func:`cep.runs.evaluate.evaluate_policy`'s schema,
plus the training record). ``train(cfg, run_dir)`` is the library entry point; ``main`` is the thin
Hydra layer.
"""

from __future__ import annotations

import json
import logging
import sys
import time
from dataclasses import replace
from pathlib import Path

import gymnasium as gym

import cep
from cep.agents.policies import PlannerPolicy, trained_policy
from cep.runs.callbacks import EpisodeLogger
from cep.runs.checkpoints import has_checkpoint, load_model, load_progress, save_checkpoint, write_episodes
from cep.runs.config import ConfigError, TrainRun, check_environment, hydra_entry, load_run_config, save_run_config
from cep.runs.curve import training_curve
from cep.runs.evaluate import describe, evaluate_policy
from cep.runs.records import write_json
from cep.runs.paper import paper_table1
from cep.runs.shaping import CapturePenalty, CellMixture, capture_penalty_function

log = logging.getLogger("cep.train")


class Interrupted(Exception):
    """Training stopped by Ctrl-C after its checkpoint was saved."""


def make_vec_env(cfg: TrainRun, env_kwargs: dict, seed: int):
    """The training envs: the run's env (or a Table 1 cell drawn per episode, ``train.cells``), its outcomes
    logged by a Monitor on the env's own reward, and ``train.capture_penalty`` added after the Monitor."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    penalty = capture_penalty_function(cfg.train.capture_penalty, cfg.agent.sac.gamma, env_kwargs["t_max"],
                                       env_kwargs["evader_max_speed"], env_kwargs["dt"])
    cells = [replace(cfg, pursuers=m, speed_ratio=v, sensing_ratio=r).env_kwargs() for v, r, m in paper_table1()]

    def factory():
        base = CellMixture(cells) if cfg.train.cells == "table1" else gym.make(cep.ENV_ID, **env_kwargs)
        env = Monitor(base, info_keywords=("is_success", "captured", "timed_out"))
        return CapturePenalty(env, penalty) if penalty is not None else env

    venv = DummyVecEnv([factory] * cfg.train.n_envs)
    venv.seed(seed)
    return venv


def model_class(cfg: TrainRun):
    from stable_baselines3 import SAC

    from cep.agents.sr2l import SR2L

    return SR2L if cfg.agent.name == "sr2l" else SAC


def build_model(cfg: TrainRun, venv, run_dir: Path | None = None):
    """A fresh SAC (IAC) or SR2L model on ``venv``, logging to ``run_dir/tb`` when given."""
    kwargs = dict(policy="MlpPolicy", env=venv, seed=cfg.seed, device=cfg.device, verbose=0,
                  **cfg.agent.sac.sb3_kwargs())
    if cfg.agent.name == "sr2l":
        kwargs.update(scaffold=cfg.agent.scaffold, planner=cfg.agent.planner.build())
    model = model_class(cfg)(**kwargs)
    if run_dir is not None:
        _attach_logger(model, run_dir)
    return model


def _attach_logger(model, run_dir: Path) -> None:
    from stable_baselines3.common.logger import configure

    model.set_logger(configure(str(run_dir / "tb"), ["tensorboard"]))


def train(cfg: TrainRun, run_dir: str | Path) -> dict:
    """Train (or, for agent=pfm, only evaluate) in ``run_dir``; returns and writes ``metrics.json``."""
    import torch

    run_dir = Path(run_dir)
    finished = _finished_metrics(cfg, run_dir)
    if finished is not None:
        log.info("%s already holds a finished run (metrics.json): skipping", run_dir)
        return finished
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(cfg.torch_threads)
    env_kwargs = check_environment(cfg)
    save_run_config(cfg, run_dir / "config.yaml")
    if cfg.agent.name == "pfm":
        policy, train_info = PlannerPolicy(cfg.agent.planner.build()), None
    else:
        model, rows, train_info = _train_model(cfg, env_kwargs, run_dir)
        write_episodes(rows, run_dir / "episodes.csv")
        training_curve(rows, run_dir / "training_curve.png",
                       f"{cfg.agent.name.upper()}, {cfg.pursuers} pursuers, seed {cfg.seed}")
        policy = trained_policy(model, cfg.eval.policy)
    result, _ = evaluate_policy(policy, cfg, env_kwargs, str(run_dir / "model.zip") if train_info else None)
    metrics = {**result, "seed": cfg.seed, "train": train_info}
    write_json(metrics, run_dir / "metrics.json")
    log.info("%s", describe(metrics))
    return metrics


def _finished_metrics(cfg: TrainRun, run_dir: Path) -> dict | None:
    """The metrics of a run in ``run_dir`` that already completed ``cfg``'s budget (so a resubmitted sweep skips it)."""
    path = run_dir / "metrics.json"
    if not path.is_file():
        return None
    metrics = json.loads(path.read_text())
    if cfg.agent.name != "pfm" and (metrics.get("train") or {}).get("episodes", 0) < cfg.train.episodes:
        return None  # a larger budget than the finished run's: resume it
    return metrics


def _train_model(cfg: TrainRun, env_kwargs: dict, run_dir: Path):
    resuming = has_checkpoint(run_dir)
    if resuming:
        rows, evals = load_progress(run_dir)
        # a resumed env cannot replay the interrupted episode's exact future; it starts afresh
        venv = make_vec_env(cfg, env_kwargs, cfg.seed + 7919 * (len(rows) + 1))
        model = load_model(model_class(cfg), run_dir, venv, device=cfg.device)
        _attach_logger(model, run_dir)
        log.info("resuming %s at %d episodes, %d steps", run_dir, len(rows), model.num_timesteps)
    else:
        rows, evals = [], []
        model = build_model(cfg, make_vec_env(cfg, env_kwargs, cfg.seed), run_dir)
    start = time.perf_counter()
    prior_steps = int(model.num_timesteps)
    callback = EpisodeLogger(cfg, run_dir, rows, evals, env_kwargs, start - (rows[-1]["wall_s"] if rows else 0),
                             checkpoint=lambda m: save_checkpoint(m, run_dir, rows))
    remaining = cfg.train.episodes - len(rows)
    if remaining > 0:
        try:
            # the episode budget stops training; the step budget is only an upper bound
            model.learn(total_timesteps=remaining * cfg.env.t_max * cfg.train.n_envs + 1, callback=callback,
                        reset_num_timesteps=not resuming, log_interval=10**9)
        except KeyboardInterrupt:
            save_checkpoint(model, run_dir, rows)
            raise Interrupted(f"interrupted after {len(rows)} episodes; checkpoint saved. "
                              f"Continue with: python -m cep.train resume={run_dir}") from None
    wall = time.perf_counter() - start
    model.save(run_dir / "model.zip")
    save_checkpoint(model, run_dir, rows)
    steps = int(model.num_timesteps) - prior_steps
    info = {"episodes": len(rows), "num_timesteps": int(model.num_timesteps), "wall_s": round(wall, 2),
            "steps_per_s": round(steps / wall, 1) if wall > 0 else None, "resumed": resuming}
    return model, rows, info


def resolve_resume(resume: str, overrides: list[str]) -> tuple[TrainRun, Path]:
    """For ``resume=<run>``: that run's saved config, except a ``train.episodes`` given on this command line."""
    run_dir = Path(resume)
    try:
        old = load_run_config(run_dir)
    except ConfigError as err:
        raise ConfigError("resume", resume, str(err)) from None
    if not has_checkpoint(run_dir):
        raise ConfigError("resume", resume, f"no checkpoint in {run_dir / 'checkpoints'}")
    ignored = []
    for item in overrides:
        if item.startswith("train.episodes="):
            old = replace(old, train=replace(old.train, episodes=int(item.split("=", 1)[1])))
        elif not item.startswith(("resume=", "hydra")):
            ignored.append(item)
    if ignored:
        log.warning("resume: the run's saved config is used; ignoring %s (only train.episodes may change)", ignored)
    return replace(old, resume=str(run_dir)), run_dir


def _task(cfg: TrainRun, hydra_cfg) -> float:
    run_dir = Path(hydra_cfg.runtime.output_dir)
    if cfg.resume:
        cfg, run_dir = resolve_resume(cfg.resume, list(hydra_cfg.overrides.task))
    try:
        metrics = train(cfg, run_dir)
    except Interrupted as err:
        print(f"cep: {err}", file=sys.stderr)
        sys.exit(130)
    return metrics["metrics"]["escape_rate"]


def main() -> None:
    hydra_entry("train", _task)


if __name__ == "__main__":
    main()
