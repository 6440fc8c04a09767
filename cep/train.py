"""Training runs: IAC (SB3 SAC), SR2L, or the PFM planner alone, composed by Hydra.

    python -m cep.train                                    # SR2L on the paper's default environment
    python -m cep.train agent=iac arena=circle pursuers=50 speed_ratio=1 sensing_ratio=2
    python -m cep.train agent=pfm                          # evaluate the planner (no training)
    python -m cep.train debug=smoke                        # a whole run in well under a minute
    python -m cep.train resume=outputs/2026-12-13/10-00-00_train_sr2l   # continue an interrupted run
    python -m cep.train -m hydra/launcher=joblib seed=0,1 agent=iac,sr2l debug=smoke

A run folder holds ``config.yaml``, ``model.zip``, ``checkpoints/`` (model, replay buffer,
progress), ``tb/`` (TensorBoard), ``episodes.csv``, ``training_curve.png`` and ``metrics.json``
(a final evaluation of the actor alone on a fixed seed bank). ``train(cfg, run_dir)`` is the
library entry point; ``main`` is the thin Hydra layer.
"""

from __future__ import annotations

import json
import logging
import sys
import time
from dataclasses import asdict, replace
from pathlib import Path

import gymnasium as gym
import numpy as np

import cep
from cep.config import Config, ConfigError, exit_with_config_error, load_run_config, register_configs, to_config
from cep.evaluate import check_environment, planner_policy, run_episodes, sb3_policy, seed_bank, summarise
from cep.plots import training_curve
from cep.records import read_rows, write_rows

log = logging.getLogger("cep.train")

CHECKPOINT_DIR = "checkpoints"
EPISODE_FIELDS = ["episode", "steps", "reward", "reward_per_step", "escaped", "captured", "timed_out",
                  "num_timesteps", "wall_s"]


class Interrupted(Exception):
    """Training stopped by Ctrl-C after its checkpoint was saved."""


def make_vec_env(cfg: Config, env_kwargs: dict, seed: int):
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    def factory():
        return Monitor(gym.make(cep.ENV_ID, **env_kwargs), info_keywords=("is_success", "captured", "timed_out"))

    venv = DummyVecEnv([factory] * cfg.train.n_envs)
    venv.seed(seed)
    return venv


def build_model(cfg: Config, venv, run_dir: Path):
    sac = asdict(cfg.agent.sac)
    net_arch = sac.pop("net_arch")
    ent_coef = sac.pop("ent_coef")
    kwargs = dict(policy="MlpPolicy", env=venv, seed=cfg.seed, device=cfg.device, verbose=0,
                  policy_kwargs={"net_arch": list(net_arch)},
                  ent_coef=ent_coef if ent_coef.startswith("auto") else float(ent_coef), **sac)
    if cfg.agent.name == "sr2l":
        kwargs.update(scaffold=cfg.agent.scaffold, planner=cfg.agent.planner.build())
    model = _model_class(cfg)(**kwargs)
    _attach_logger(model, run_dir)
    return model


def _attach_logger(model, run_dir: Path) -> None:
    from stable_baselines3.common.logger import configure

    model.set_logger(configure(str(run_dir / "tb"), ["tensorboard"]))


def _episode_callback(cfg: Config, run_dir: Path, rows: list[dict], target_episodes: int, start_time: float,
                      evals: list[dict], env_kwargs: dict):
    from stable_baselines3.common.callbacks import BaseCallback

    class EpisodeCallback(BaseCallback):
        """Per-episode records, TensorBoard scalars, a progress bar, checkpoints; stops at the episode budget."""

        def _on_training_start(self) -> None:
            self.bar, self.checkpoint_due = None, False
            if cfg.train.progress_bar:
                from tqdm.auto import tqdm

                self.bar = tqdm(total=target_episodes, initial=len(rows), unit="ep", desc=f"train {cfg.agent.name}",
                                dynamic_ncols=True)

        def _on_step(self) -> bool:
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if done and "episode" in info:
                    self._end_episode(info)
            if len(rows) < target_episodes:
                return True
            # SB3 stores a step's transition after this hook and skips it when training stops here:
            # store the budget's last transition first, so the final buffer holds every step
            loc = self.locals
            self.model._store_transition(self.model.replay_buffer, loc["buffer_actions"], loc["new_obs"],
                                         loc["rewards"], loc["dones"], loc["infos"])
            return False

        def _on_rollout_end(self) -> None:
            # after SB3 stored the step's transitions, so a checkpoint's buffer matches its step count
            if self.checkpoint_due:
                save_checkpoint(self.model, run_dir, rows)
                self.checkpoint_due = False

        def _end_episode(self, info: dict) -> None:
            ep = info["episode"]
            row = {"episode": len(rows) + 1, "steps": int(ep["l"]), "reward": float(ep["r"]),
                   "reward_per_step": float(ep["r"]) / int(ep["l"]), "escaped": bool(info["is_success"]),
                   "captured": bool(info["captured"]), "timed_out": bool(info["timed_out"]),
                   "num_timesteps": int(self.num_timesteps), "wall_s": round(time.perf_counter() - start_time, 2)}
            if hasattr(self.model, "pop_scaffold_stats"):
                row.update(self.model.pop_scaffold_stats())
            rows.append(row)
            recent = rows[-20:]
            for key in ("escaped", "captured", "timed_out"):
                self.logger.record(f"episode/{key}_rate", float(np.mean([r[key] for r in recent])))
            self.logger.record("episode/reward_per_step", row["reward_per_step"])
            self.logger.record("episode/reward", row["reward"])
            self.logger.record("episode/steps", row["steps"])
            for key in ("takeover_rate", "d_f_median", "d_f_mean_clipped"):
                if key in row:
                    self.logger.record(f"sr2l/{key}", row[key])
            self.logger.dump(self.num_timesteps)
            if self.bar is not None:
                self.bar.update(1)
                self.bar.set_postfix(train_escape=f"{np.mean([r['escaped'] for r in recent]):.2f}",
                                     r_step=f"{row['reward_per_step']:.3f}", steps=self.num_timesteps)
            if cfg.train.eval_every and len(rows) % cfg.train.eval_every == 0:
                self._evaluate()
            every = cfg.train.checkpoint_every
            if every and len(rows) % every == 0 and len(rows) < target_episodes:
                self.checkpoint_due = True

        def _evaluate(self) -> None:
            """The actor alone on the first seeds of the eval bank: the honest learning curve."""
            episodes = run_episodes(env_kwargs, sb3_policy(self.model),
                                    seed_bank(cfg.eval.seed, cfg.train.eval_episodes), cfg.eval.batch)
            summary = summarise(episodes)
            evals.append({"episode": len(rows), "num_timesteps": int(self.num_timesteps),
                          **{k: summary[k] for k in ("escape_rate", "capture_rate", "timeout_rate",
                                                     "mean_escape_steps", "mean_reward_per_step")}})
            for key in ("escape_rate", "capture_rate", "mean_reward_per_step"):
                self.logger.record(f"eval/{key}", summary[key])
            self.logger.dump(self.num_timesteps)
            write_rows(evals, run_dir / "evals.csv")

        def _on_training_end(self) -> None:
            if self.bar is not None:
                self.bar.close()

    return EpisodeCallback()


def save_checkpoint(model, run_dir: Path, rows: list[dict]) -> Path:
    """Model, replay buffer and progress, written to temporary names first so a crash never leaves half a checkpoint."""
    ckpt = run_dir / CHECKPOINT_DIR
    ckpt.mkdir(parents=True, exist_ok=True)
    model.save(ckpt / "model.tmp.zip")
    model.save_replay_buffer(ckpt / "replay_buffer.tmp.pkl")
    (ckpt / "model.tmp.zip").replace(ckpt / "model.zip")
    (ckpt / "replay_buffer.tmp.pkl").replace(ckpt / "replay_buffer.pkl")
    write_episodes(rows, run_dir / "episodes.csv")
    state = {"episodes": len(rows), "num_timesteps": int(model.num_timesteps)}
    (ckpt / "state.json").write_text(json.dumps(state))
    log.info("checkpoint: %d episodes, %d steps -> %s", len(rows), model.num_timesteps, ckpt)
    return ckpt


def write_episodes(rows: list[dict], path: Path) -> None:
    write_rows(rows, path, EPISODE_FIELDS)


def evaluate_run(cfg: Config, env_kwargs: dict, model=None) -> dict:
    """The final evaluation: the actor alone (or the planner for agent=pfm) on the fixed seed bank."""
    if model is None:
        policy = planner_policy(cfg.agent.planner.build())
    else:
        policy = sb3_policy(model)
    start = time.perf_counter()
    episodes = run_episodes(env_kwargs, policy, seed_bank(cfg.eval.seed, cfg.eval.episodes), cfg.eval.batch)
    out = summarise(episodes)
    out["wall_s"] = round(time.perf_counter() - start, 2)
    out["seed_bank"] = {"first_seed": cfg.eval.seed, "episodes": cfg.eval.episodes}
    return out


def train(cfg: Config, run_dir: str | Path) -> dict:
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
    save_config(cfg, run_dir / "config.yaml")
    metrics: dict = {"agent": cfg.agent.name, "seed": cfg.seed, "env": env_kwargs}
    model = None
    if cfg.agent.name != "pfm":
        model, rows, train_info = _train_model(cfg, env_kwargs, run_dir)
        metrics["train"] = train_info
        write_episodes(rows, run_dir / "episodes.csv")
        training_curve(rows, run_dir / "training_curve.png",
                       f"{cfg.agent.name.upper()}, {cfg.pursuers} pursuers, seed {cfg.seed}")
    metrics["eval"] = evaluate_run(cfg, env_kwargs, model)
    (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=2))
    ev = metrics["eval"]
    log.info("%s: escape %.3f, capture %.3f, time-out %.3f over %d episodes; mean escape time %s steps",
             cfg.agent.name, ev["escape_rate"], ev["capture_rate"], ev["timeout_rate"], ev["episodes"],
             None if ev["mean_escape_steps"] is None else round(ev["mean_escape_steps"], 1))
    return metrics


def save_config(cfg: Config, path: Path) -> None:
    """The resolved, typed config of a run: what ``resume=`` and ``cep.evaluate model=`` read back."""
    from omegaconf import OmegaConf

    path.write_text(OmegaConf.to_yaml(OmegaConf.structured(cfg)))


def _finished_metrics(cfg: Config, run_dir: Path) -> dict | None:
    """The metrics of a run in ``run_dir`` that already completed ``cfg``'s budget (so a resubmitted sweep skips it)."""
    path = run_dir / "metrics.json"
    if not path.is_file():
        return None
    metrics = json.loads(path.read_text())
    if cfg.agent.name != "pfm" and metrics.get("train", {}).get("episodes", 0) < cfg.train.episodes:
        return None  # a larger budget than the finished run's: resume it
    return metrics


def _train_model(cfg: Config, env_kwargs: dict, run_dir: Path):
    ckpt = run_dir / CHECKPOINT_DIR
    resuming = (ckpt / "state.json").exists()
    rows: list[dict] = read_rows(run_dir / "episodes.csv") if resuming else []
    evals: list[dict] = read_rows(run_dir / "evals.csv") if resuming and (run_dir / "evals.csv").exists() else []
    if resuming:
        state = json.loads((ckpt / "state.json").read_text())
        rows = rows[: state["episodes"]]
        evals = [e for e in evals if e["episode"] <= len(rows)]
        # a resumed env cannot replay the interrupted episode's exact future; it starts afresh
        venv = make_vec_env(cfg, env_kwargs, cfg.seed + 7919 * (len(rows) + 1))
        cls = _model_class(cfg)
        model = cls.load(ckpt / "model.zip", env=venv, device=cfg.device)
        model.load_replay_buffer(ckpt / "replay_buffer.pkl")
        _attach_logger(model, run_dir)
        log.info("resuming %s at %d episodes, %d steps", run_dir, len(rows), model.num_timesteps)
    else:
        venv = make_vec_env(cfg, env_kwargs, cfg.seed)
        model = build_model(cfg, venv, run_dir)
    start = time.perf_counter()
    prior_steps = int(model.num_timesteps)
    remaining = cfg.train.episodes - len(rows)
    callback = _episode_callback(cfg, run_dir, rows, cfg.train.episodes, start - (rows[-1]["wall_s"] if rows else 0),
                                 evals, env_kwargs)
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


def _model_class(cfg: Config):
    from stable_baselines3 import SAC

    from cep.sr2l import SR2L

    return SR2L if cfg.agent.name == "sr2l" else SAC


def _resolve_resume(resume: str, overrides: list[str]) -> tuple[Config, Path]:
    """For ``resume=<run>``: that run's saved config, except a ``train.episodes`` given on this command line."""
    run_dir = Path(resume)
    try:
        old = load_run_config(run_dir)
    except ConfigError as err:
        raise ConfigError(f"resume={resume!r}: {err}") from None
    if not (run_dir / CHECKPOINT_DIR / "state.json").is_file():
        raise ConfigError(f"resume={resume!r}: no checkpoint in {run_dir / CHECKPOINT_DIR}")
    ignored = []
    for item in overrides:
        if item.startswith("train.episodes="):
            old = replace(old, train=replace(old.train, episodes=int(item.split("=", 1)[1])))
        elif not item.startswith(("resume=", "hydra")):
            ignored.append(item)
    if ignored:
        log.warning("resume: the run's saved config is used; ignoring %s (only train.episodes may change)", ignored)
    return replace(old, resume=str(run_dir)), run_dir


register_configs()


def _hydra_main():
    import hydra
    from hydra.core.hydra_config import HydraConfig

    @hydra.main(config_path="../conf", config_name="config", version_base="1.3")
    def main(cfg) -> float:
        hydra_cfg = HydraConfig.get()
        run_dir = Path(hydra_cfg.runtime.output_dir)
        try:
            typed = to_config(cfg)
            if typed.resume:
                typed, run_dir = _resolve_resume(typed.resume, list(hydra_cfg.overrides.task))
            metrics = train(typed, run_dir)
        except ConfigError as err:
            exit_with_config_error(err)
        except Interrupted as err:
            print(f"cep: {err}", file=sys.stderr)
            sys.exit(130)
        return metrics["eval"]["escape_rate"]

    main()


if __name__ == "__main__":
    _hydra_main()
