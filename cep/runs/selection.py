"""The run's model chosen by validation (``train.select_every``): every N episodes the actor alone plays the
selection's cells on a seed bank of its own (``train.select_seed``, disjoint from the evaluation's), and the best
snapshot so far is kept as ``model_selected.zip`` (and in each checkpoint); at the end the final checkpoint's copy
becomes the run's ``model.zip`` and the last snapshot ``model_last.zip`` (:mod:`cep.runs.train`). SB3's
``EvalCallback(best_model_save_path=...)`` does the same on one env.

The score is the escape rate over all the selection's episodes (each cell weighs the same), ties broken by the
mean reward per step; a later snapshot replaces the best only when strictly better. Every snapshot sees the same
seeds, so two snapshots are compared on paired episodes. The selection plays its own envs with the actor's
deterministic action, so a run trains exactly as it would without it (tests/test_selection.py).
"""

from __future__ import annotations

import shutil
from pathlib import Path

from cep.agents.policies import trained_policy
from cep.runs.config import TrainRun
from cep.runs.episodes import run_episodes, seed_bank
from cep.runs.evaluate import summarise
from cep.runs.paper import cells_env_kwargs
from cep.runs.records import read_rows, save_model, write_rows

#: in the run folder: the best snapshot so far; at the end the last one (model.zip becomes the selected one)
SELECTED_MODEL, LAST_MODEL = "model_selected.zip", "model_last.zip"
#: one row per validation: episode, num_timesteps, escape_rate, mean_reward_per_step, selected (the best so far)
SELECTION_FILE = "selection.csv"


def selection_cells(cfg: TrainRun) -> list[dict]:
    """The env keywords of the cells the selection plays: ``train.select_cells`` (``training``: those of
    ``train.cells``), the run's own env for ``default``."""
    which = cfg.train.cells if cfg.train.select_cells == "training" else cfg.train.select_cells
    return cells_env_kwargs(cfg, which)


class Selection:
    """The validations of a run so far and its best snapshot (``run_dir/model_selected.zip``).

    :param cfg: the run's config (``train.select_*``)
    :param run_dir: the run folder
    :param rows: the validations so far (a resumed run's, from its checkpoint)
    """

    def __init__(self, cfg: TrainRun, run_dir: Path, rows: list[dict] | None = None):
        self.cfg, self.run_dir, self.rows = cfg, Path(run_dir), list(rows or [])
        self.cells = selection_cells(cfg)
        self.seeds = seed_bank(cfg.train.select_seed, cfg.train.select_episodes)

    @property
    def best(self) -> dict | None:
        """The validation row of the snapshot kept (the earliest of the best score)."""
        chosen = [row for row in self.rows if row["selected"]]
        return chosen[-1] if chosen else None

    def due(self, episodes: int) -> bool:
        return episodes % self.cfg.train.select_every == 0 and not self.validated(episodes)

    def validated(self, episodes: int) -> bool:
        return any(row["episode"] == episodes for row in self.rows)

    def validate(self, model, episodes: int) -> dict:
        """Play the actor alone on every cell's seed bank; keep the model when it scores best so far."""
        policy = trained_policy(model, "actor")
        summary = summarise([e for kwargs in self.cells
                             for e in run_episodes(kwargs, policy, self.seeds, self.cfg.eval.batch)])
        row = {"episode": episodes, "num_timesteps": int(model.num_timesteps),
               **{key: summary[key] for key in ("escape_rate", "mean_reward_per_step")}}
        best = self.best
        row["selected"] = best is None or _score(row) > _score(best)
        if row["selected"]:
            save_model(model, self.run_dir / SELECTED_MODEL)
        self.rows.append(row)
        write_rows(self.rows, self.run_dir / SELECTION_FILE)
        return row

    def save_into(self, folder: Path) -> None:
        """Copy the validations and the selected snapshot into a checkpoint being written."""
        write_rows(self.rows, folder / SELECTION_FILE)
        if self.best is not None:
            shutil.copyfile(self.run_dir / SELECTED_MODEL, folder / SELECTED_MODEL)

    @classmethod
    def restore(cls, cfg: TrainRun, run_dir: Path, ckpt: Path) -> "Selection":
        """The selection as the checkpoint left it (a later validation's snapshot, lost with the crash, is
        replaced by the checkpoint's)."""
        rows = read_rows(ckpt / SELECTION_FILE) if (ckpt / SELECTION_FILE).is_file() else []
        if (ckpt / SELECTED_MODEL).is_file():
            shutil.copyfile(ckpt / SELECTED_MODEL, Path(run_dir) / SELECTED_MODEL)
        return cls(cfg, run_dir, rows)


def _score(row: dict) -> tuple[float, float]:
    return row["escape_rate"], row["mean_reward_per_step"]
