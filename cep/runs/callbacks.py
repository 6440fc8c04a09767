"""The training run's SB3 callback: per-episode records, TensorBoard scalars, a progress bar, evaluations of the
actor alone, the model selection's validations, checkpoints, and the stop at the episode budget."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from cep.agents.policies import trained_policy
from cep.runs.config import TrainRun
from cep.runs.evaluate import evaluate_policy
from cep.runs.records import write_rows
from cep.runs.selection import Selection

#: the outcome rates logged to TensorBoard are over this many latest episodes
RECENT = 20


class EpisodeLogger(BaseCallback):
    """Records each finished episode in ``rows`` and stops training when ``target_episodes`` are done.

    :param cfg: the run's config
    :param run_dir: the run folder (``evals.csv`` is written there)
    :param rows: the episode records so far (a resumed run's included); appended to in place
    :param evals: the evaluations of the actor alone so far; appended to in place
    :param env_kwargs: the env the evaluations play in
    :param start_time: ``time.perf_counter()`` at the run's start, earlier segments included
    :param checkpoint: ``checkpoint(model)`` saves a checkpoint (called between two steps, after the update)
    :param selection: the model selection (``train.select_every``), or None
    """

    def __init__(self, cfg: TrainRun, run_dir: Path, rows: list[dict], evals: list[dict], env_kwargs: dict,
                 start_time: float, checkpoint: Callable, selection: Selection | None = None):
        super().__init__()
        self.cfg, self.run_dir, self.rows, self.evals, self.selection = cfg, run_dir, rows, evals, selection
        self.env_kwargs, self.start_time, self.checkpoint = env_kwargs, start_time, checkpoint
        self.bar, self.checkpoint_due = None, False

    def _on_training_start(self) -> None:
        if self.cfg.train.progress_bar:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=self.cfg.train.episodes, initial=len(self.rows), unit="ep",
                            desc=f"train {self.cfg.agent.name}", dynamic_ncols=True)

    def _on_step(self) -> bool:
        for done, info in zip(self.locals["dones"], self.locals["infos"]):
            if done and "episode" in info:
                self.end_episode(info)
        if len(self.rows) < self.cfg.train.episodes:
            return True
        # SB3 stores a step's transition after this hook and skips it when training stops here:
        # store the budget's last transition first, so the final buffer holds every step
        loc = self.locals
        self.model._store_transition(self.model.replay_buffer, loc["buffer_actions"], loc["new_obs"],
                                     loc["rewards"], loc["dones"], loc["infos"])
        return False

    def _on_rollout_start(self) -> None:
        # between two env steps, after SB3 stored the last one's transition and made its update: a run resumed from
        # here goes on as this one does (cep.runs.checkpoints)
        if self.checkpoint_due:
            self.checkpoint(self.model)
            self.checkpoint_due = False

    def end_episode(self, info: dict) -> None:
        ep, rows = info["episode"], self.rows
        row = {"episode": len(rows) + 1, "steps": int(ep["l"]), "reward": float(ep["r"]),
               "reward_per_step": float(ep["r"]) / int(ep["l"]), "escaped": bool(info["is_success"]),
               "captured": bool(info["captured"]), "timed_out": bool(info["timed_out"]),
               "num_timesteps": int(self.num_timesteps), "wall_s": round(time.perf_counter() - self.start_time, 2)}
        if hasattr(self.model, "pop_scaffold_stats"):
            row.update(self.model.pop_scaffold_stats())
        rows.append(row)
        recent = rows[-RECENT:]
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
                                 r_step=f"{row['reward_per_step']:.3f}", steps=f"{self.num_timesteps:,}")
        if len(rows) < self.cfg.train.episodes:  # the budget's last episode: in finish(), after the last update
            self.evaluate_and_validate()
            every = self.cfg.train.checkpoint_every
            self.checkpoint_due = bool(every) and len(rows) % every == 0

    def evaluate_and_validate(self) -> None:
        """The actor-alone evaluation and the model selection's validation due after this many episodes."""
        train, episodes = self.cfg.train, len(self.rows)
        if train.eval_every and episodes % train.eval_every == 0 and not any(
                row["episode"] == episodes for row in self.evals):
            self.evaluate_actor()
        if self.selection is not None and self.selection.due(episodes):
            self.validate()

    def finish(self) -> None:
        """After the last update: the last episode's evaluation if due, and its validation (the last snapshot is
        always a candidate)."""
        self.evaluate_and_validate()
        if self.selection is not None and not self.selection.validated(len(self.rows)):
            self.validate()

    def evaluate_actor(self) -> None:
        """The actor alone on the first seeds of the eval bank: the honest learning curve."""
        cfg = replace(self.cfg, eval=replace(self.cfg.eval, episodes=self.cfg.train.eval_episodes))
        result, _ = evaluate_policy(trained_policy(self.model, "actor"), cfg, self.env_kwargs)
        summary = result["metrics"]
        self.evals.append({"episode": len(self.rows), "num_timesteps": int(self.num_timesteps),
                           **{k: summary[k] for k in ("escape_rate", "capture_rate", "timeout_rate",
                                                      "mean_escape_steps", "mean_reward_per_step")}})
        for key in ("escape_rate", "capture_rate", "mean_reward_per_step"):
            self.logger.record(f"eval/{key}", summary[key])
        self.logger.dump(self.num_timesteps)
        write_rows(self.evals, self.run_dir / "evals.csv")

    def validate(self) -> None:
        """The model selection's validation of the actor alone now (its TensorBoard scalars too)."""
        row = self.selection.validate(self.model, len(self.rows))
        for key in ("escape_rate", "mean_reward_per_step"):
            self.logger.record(f"select/{key}", row[key])
        self.logger.dump(self.num_timesteps)

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()
