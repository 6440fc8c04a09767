"""Training runs: IAC (SB3 SAC), SR2L, or the PFM planner alone, composed by Hydra (conf/train.yaml).

    python -m cep.train                                    # SR2L on the paper's default environment
    python -m cep.train agent=iac arena=circle pursuers=50 speed_ratio=1 sensing_ratio=2
    python -m cep.train agent=planner planner=search       # evaluate a planner (no training)
    python -m cep.train agent=sr2l planner=straight        # SR2L scaffolded by another planner
    python -m cep.train debug=smoke                        # a whole run in well under a minute
    python -m cep.train resume=outputs/<date>/<time>_train_sr2l       # continue an interrupted run
    python -m cep.train -m hydra/launcher=joblib seed=0,1 agent=iac,sr2l debug=smoke

A run folder holds ``config.yaml``, ``model.zip``, ``checkpoints/`` (the last two complete
checkpoints, :mod:`cep.runs.checkpoints`), ``tb/`` (TensorBoard), ``episodes.csv``,
``training_curve.png``, ``train.log`` (a resumed run appends to it) and ``metrics.json`` (the
final evaluation on the fixed seed bank, :func:`cep.runs.evaluate.evaluate_policy`'s schema,
plus the training record; ``train.wall_s`` is the total over the run's segments). With
``train.select_every``, ``model.zip`` is the snapshot chosen by validation, ``model_last.zip`` the last
and ``selection.csv`` the validations (:mod:`cep.runs.selection`).
``train(cfg, run_dir)`` is the library entry point; ``main`` is the thin Hydra layer.
"""

from __future__ import annotations

import contextlib
import json
import logging
import shutil
import signal
import sys
import threading
import time
import warnings
from dataclasses import replace
from datetime import datetime
from pathlib import Path

import gymnasium as gym

import cep
from cep.agents.buffers import seeded_buffer
from cep.agents.policies import PlannerPolicy, trained_policy
from cep.runs.banks import bank_name
from cep.runs.callbacks import EpisodeLogger
from cep.runs.checkpoints import (has_checkpoint, latest_checkpoint, load_model, load_progress, save_checkpoint,
                                  start_from, write_episodes)
from cep.runs.command_line import hydra_entry, precheck, quote_override
from cep.runs.config import ConfigError, TrainRun, dotted_get
from cep.runs.start_up import check_environment
from cep.runs.curve import training_curve
from cep.runs.evaluate import describe, evaluate_policy
from cep.runs.records import copy_file, read_rows, save_model, sha256_file, write_json
from cep.runs.run_files import load_run_config, save_run_config
from cep.runs.paper import table1_cells
from cep.runs.selection import LAST_MODEL, SELECTED_MODEL, SELECTION_FILE, Selection
from cep.runs.shaping import CapturePenalty, CellMixture, EpisodeStarts, TrainingStarts, capture_penalty_function

log = logging.getLogger("cep.train")


#: in the run folder with train.distil_rounds: the model as SAC trained it (model.zip is then the distilled one)
BEFORE_DISTIL = "model_before_distil.zip"
#: in the run folder with train.distil_rounds: the distillation's completed rounds, then its record (DONE.json)
DISTIL_DIR = "distil"
#: in the run folder with train.distil_iterations > 1: each iteration's validation and the best one's model
DISTIL_SELECTION = "distil_selection"


class Interrupted(Exception):
    """Training stopped by Ctrl-C (SIGINT) or SIGTERM after its checkpoint was saved; ``exit_code`` 128 + the
    signal's number, as a shell reports it."""

    def __init__(self, message: str, exit_code: int = 130):
        super().__init__(message)
        self.exit_code = exit_code


class _Terminated(KeyboardInterrupt):
    """SIGTERM (what SLURM sends before it preempts or times out a job) raised where Ctrl-C would be."""


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """Within the block SIGTERM stops training as Ctrl-C does: a checkpoint, then the line that says how to resume.
    Only the main thread can own a signal handler; elsewhere (a launcher's worker thread) the default stays."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def terminate(signum, frame):
        raise _Terminated

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def make_vec_env(cfg: TrainRun, env_kwargs: dict, first_episode: int = 0):
    """The training envs: the run's env (or a Table 1 cell drawn per episode, ``train.cells``), each episode from
    the run's training bank starting at episode ``first_episode`` (:class:`cep.runs.shaping.TrainingStarts`), its
    outcomes logged by a Monitor on the env's own reward, and ``train.capture_penalty`` added after the Monitor."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    penalty = training_capture_penalty(cfg)
    cells = [replace(cfg, pursuers=m, speed_ratio=v, sensing_ratio=r).env_kwargs() for v, r, m in training_cells(cfg)]
    starts = EpisodeStarts(cfg.seed, first_episode)

    def factory():
        base = CellMixture(cells) if cells else gym.make(cep.ENV_ID, **env_kwargs)
        env = Monitor(TrainingStarts(base, starts), info_keywords=("is_success", "captured", "timed_out"))
        return CapturePenalty(env, penalty) if penalty is not None else env

    return DummyVecEnv([factory] * cfg.train.n_envs)


def training_cells(cfg: TrainRun) -> list[tuple[float, float, int]]:
    """The (V', R', pursuers) cells ``train.cells`` draws from per episode; none for the run's own env."""
    return table1_cells(cfg.train.cells)


def training_capture_penalty(cfg: TrainRun):
    """``train.capture_penalty`` as a function of the capture step (None: no penalty)."""
    env = cfg.env_kwargs()
    return capture_penalty_function(cfg.train.capture_penalty, cfg.agent.sac.gamma, env["t_max"],
                                    env["evader_max_speed"], env["dt"])


def model_class(cfg: TrainRun):
    from stable_baselines3 import SAC

    from cep.agents.sr2l import SR2L

    return SR2L if cfg.agent.name == "sr2l" else SAC


def build_model(cfg: TrainRun, venv, run_dir: Path | None = None):
    """A fresh SAC (IAC) or SR2L model on ``venv``, logging to ``run_dir/tb`` when given."""
    kwargs = dict(policy="MlpPolicy", env=venv, seed=cfg.seed, device=cfg.device, verbose=0,
                  **cfg.agent.sac.sb3_kwargs())
    if cfg.agent.name == "sr2l":  # SR2L chooses its own seeded buffer
        kwargs.update(scaffold=cfg.agent.scaffold, planner=cfg.build_planner(),
                      capture_penalty=training_capture_penalty(cfg))
    else:  # IAC's buffer samples with a generator of the run's (cep.agents.buffers), not NumPy's global one
        kwargs["replay_buffer_class"], kwargs["replay_buffer_kwargs"] = seeded_buffer(
            cfg.agent.sac.n_steps, cfg.agent.sac.gamma, cfg.seed)
    with warnings.catch_warnings():  # SB3 warns that n_steps is ignored with a custom buffer: it is passed to it
        warnings.filterwarnings("ignore", message=".*n_steps.*is ignored")
        model = model_class(cfg)(**kwargs)
    if cfg.train.init_from is not None:
        start_from(model, cfg.train.init_from)
    if run_dir is not None:
        _attach_logger(model, run_dir)
    return model


def _attach_logger(model, run_dir: Path) -> None:
    from stable_baselines3.common.logger import configure

    model.set_logger(configure(str(run_dir / "tb"), ["tensorboard"]))


def train(cfg: TrainRun, run_dir: str | Path) -> dict:
    """Train (or, for agent=planner, only evaluate) in ``run_dir``; returns and writes ``metrics.json``. A file that
    cannot be written (a full disk, a read-only folder) stops it with :class:`Interrupted`, whose line names the path,
    the error and the last complete checkpoint to resume from."""
    try:
        return _train(cfg, Path(run_dir))
    except OSError as err:
        raise Interrupted(_write_failure(err, Path(run_dir)), 1) from None


def _write_failure(err: OSError, run_dir: Path) -> str:
    """The one line for a training stopped by ``err``: what failed, and what is kept."""
    where = f"{err.filename}: " if err.filename else ""
    try:
        kept = f"the last complete checkpoint, {latest_checkpoint(run_dir)[0]}, is kept. Continue with: " \
               f"python -m cep.train resume={run_dir}"
    except (ConfigError, OSError):
        kept = "no complete checkpoint was written yet: the run starts again"
    return f"could not write {where}{err.strerror or err}; {kept}"


def _train(cfg: TrainRun, run_dir: Path) -> dict:
    import torch

    finished = _finished_metrics(cfg, run_dir)
    if finished is not None:
        log.info("%s already holds a finished run (metrics.json): skipping", run_dir)
        return finished
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(cfg.torch_threads)
    env_kwargs = check_environment(cfg)
    save_run_config(cfg, run_dir / "config.yaml")
    if cfg.agent.name == "planner":
        policy, train_info = PlannerPolicy(cfg.build_planner()), None
    else:
        model, rows, train_info = _train_model(cfg, env_kwargs, run_dir)
        train_info["episodes"] = len(rows)
        write_episodes(rows, run_dir / "episodes.csv")
        training_curve(rows, run_dir / "training_curve.png",
                       f"{cfg.agent.name.upper()}, {cfg.pursuers} pursuers, seed {cfg.seed}")
        policy = trained_policy(model, cfg.eval.policy)
    log.info("final evaluation: %s, %d episodes of the %s bank", policy.label, cfg.eval.episodes,
             bank_name(cfg.eval.first_seed))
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
    try:
        metrics = json.loads(path.read_text())
    except (OSError, ValueError):  # written atomically, so only damaged from outside: the run is finished again
        log.warning("%s is unreadable: finishing the run again from its checkpoint", path)
        return None
    if cfg.agent.name != "planner" and ((metrics.get("train") or {}).get("episodes", 0) < cfg.train.episodes):
        return None  # a larger budget than the finished run's: resume it
    return metrics


def _train_model(cfg: TrainRun, env_kwargs: dict, run_dir: Path):
    """The run's stages, each of which a resumed run finds done or goes on with: SAC training to the budget (from its
    newest checkpoint), the trained model kept from the final checkpoint, the distillation (from its last completed
    round). Returns the model to evaluate, the episode records and the training record."""
    final, rows, info, selection = _learn(cfg, env_kwargs, run_dir)
    trained = _keep_trained_model(cfg, run_dir, final, selection)
    if selection is not None:
        info["selected"] = {k: selection.best[k] for k in ("episode", "num_timesteps", "escape_rate",
                                                          "mean_reward_per_step")}
    model = model_class(cfg).load(trained, device=cfg.device)
    if cfg.train.distil_rounds:
        model, info["distil"] = _distil(model, cfg, run_dir)
    return model, rows, info


def _learn(cfg: TrainRun, env_kwargs: dict, run_dir: Path):
    """SAC training until the episode budget, from the run's newest checkpoint if it has one; (the final
    checkpoint, the episode records, the training record, the model selection or None)."""
    resuming = has_checkpoint(run_dir)
    if resuming:
        ckpt, state = latest_checkpoint(run_dir)  # the newest complete one; a ConfigError when none is
        rows, evals = load_progress(ckpt)
        selection = Selection.restore(cfg, run_dir, ckpt) if cfg.train.select_every else None
        if len(rows) >= cfg.train.episodes:  # trained to the budget already: the later stages go on from here
            return ckpt, rows, _training_record(state, state["num_timesteps"], None, resuming), selection
        venv = make_vec_env(cfg, env_kwargs, first_episode=len(rows))  # the episode the checkpoint was to play
        extra = {"capture_penalty": training_capture_penalty(cfg)} if cfg.agent.name == "sr2l" else {}
        model = load_model(model_class(cfg), ckpt, venv, device=cfg.device, **extra)
        _attach_logger(model, run_dir)
        earlier = list(state.get("segments_wall_s") or [state.get("wall_s", 0.0)])
        log.info("resuming %s at %d episodes, %d steps (checkpoint %s)", run_dir, len(rows), model.num_timesteps,
                 ckpt.name)
    else:
        rows, evals, earlier = [], [], []
        selection = Selection(cfg, run_dir) if cfg.train.select_every else None
        model = build_model(cfg, make_vec_env(cfg, env_kwargs), run_dir)
    start = time.perf_counter()

    def segments() -> list[float]:
        """Wall time of each training segment: the earlier ones (from the checkpoint) and this one so far."""
        return [*earlier, round(time.perf_counter() - start, 2)]

    def checkpoint(m, walls: list[float] | None = None) -> Path:
        return save_checkpoint(m, run_dir, rows, evals, walls or segments(), selection and selection.save_into)

    prior_steps = int(model.num_timesteps)
    callback = EpisodeLogger(cfg, run_dir, rows, evals, env_kwargs, start - sum(earlier), checkpoint=checkpoint,
                             selection=selection)
    try:
        with _sigterm_as_interrupt():
            # the episode budget stops training; the step budget is only an upper bound
            model.learn(total_timesteps=(cfg.train.episodes - len(rows)) * cfg.env.t_max * cfg.train.n_envs + 1,
                        callback=callback, reset_num_timesteps=not resuming, log_interval=10**9)
    except KeyboardInterrupt as err:
        checkpoint(model)
        terminated = isinstance(err, _Terminated)
        raise Interrupted(f"{'terminated (SIGTERM)' if terminated else 'interrupted'} after {len(rows)} episodes; "
                          f"checkpoint saved. Continue with: python -m cep.train resume={run_dir}",
                          128 + signal.SIGTERM if terminated else 130) from None
    except SystemExit:  # submitit's handler of a preemption or time-out signal, which has requeued the job
        checkpoint(model)
        log.warning("stopped by the cluster after %d episodes: checkpoint saved in %s; the requeued job continues "
                    "from it", len(rows), run_dir)
        raise
    _last_update(model)
    callback.finish()
    wall, walls = time.perf_counter() - start, segments()
    final = checkpoint(model, walls)
    info = _training_record({"segments_wall_s": walls}, int(model.num_timesteps), wall, resuming,
                            int(model.num_timesteps) - prior_steps)
    if getattr(model, "counterfactuals_stored", 0):  # what counterfactual reflection cost (this segment)
        info["counterfactual_us_per_step"] = round(1e6 * model.counterfactual_seconds / max(info["steps"], 1), 1)
    return final, rows, info, selection


def _last_update(model) -> None:
    """The update SB3 skips after the budget's last step (its loop stops before training on it): made here, so that
    the final model, and a run whose budget is raised later (``resume=... train.episodes=``), are those of a longer
    run at the same step. With updates after every step (``agent.sac.train_freq=1``) only."""
    if model.train_freq.frequency == 1 and model.num_timesteps > model.learning_starts:
        model.train(gradient_steps=model.gradient_steps, batch_size=model.batch_size)


def _training_record(state: dict, num_timesteps: int, wall: float | None, resumed: bool, steps: int = 0) -> dict:
    """The training part of ``metrics.json``: episodes, steps, the wall time of each segment and in all."""
    walls = list(state.get("segments_wall_s") or [state.get("wall_s", 0.0)])
    return {"episodes": None, "num_timesteps": num_timesteps, "wall_s": round(sum(walls), 2),
            "segments_wall_s": walls, "steps": steps,
            "steps_per_s": round(steps / wall, 1) if wall else None, "resumed": resumed}


def _keep_trained_model(cfg: TrainRun, run_dir: Path, final: Path, selection: Selection | None) -> Path:
    """The trained model, copied from the final checkpoint to ``model.zip`` (``model_before_distil.zip`` when a
    distillation follows): the last snapshot, or the one chosen by validation (the last then as ``model_last.zip``).
    Copies, so a run resumed after this stage makes the same files again."""
    target = run_dir / (BEFORE_DISTIL if cfg.train.distil_rounds else "model.zip")
    if selection is None:
        return copy_file(final / "model.zip", target)
    copy_file(final / "model.zip", run_dir / LAST_MODEL)
    copy_file(final / SELECTED_MODEL, target)
    (run_dir / SELECTED_MODEL).unlink(missing_ok=True)  # the checkpoint holds it
    return target


def _distil(model, cfg: TrainRun, run_dir: Path) -> tuple:
    """The trained model's deployed policy (``model_before_distil.zip``, the teacher) copied into its actor
    (train.distil_rounds), each round sealed in ``distil/`` so that a resumed run goes on after the last one; the
    distilled model becomes ``model.zip``, and ``distil/DONE.json`` records it (the rounds' labels are then
    dropped). Returns the distilled model and what the distillation did. With ``train.distil_iterations`` = n > 1,
    iteration k (in ``distil/``, then ``distil_2/`` ...) distils the deployed policy of the model iteration k - 1
    made (``model_distil_<k-1>.zip``; the trained model for k = 1) into ``model_distil_<k>.zip``, each iteration's
    actor alone is validated (``distil_selection/``) and the best is copied to ``model.zip``."""
    n = cfg.train.distil_iterations
    if n == 1:
        return _distil_once(model, run_dir / BEFORE_DISTIL, run_dir / "model.zip", run_dir / DISTIL_DIR, cfg)[:2]
    folder = run_dir / DISTIL_SELECTION
    folder.mkdir(exist_ok=True)
    selection = Selection(cfg, folder, read_rows(folder / SELECTION_FILE) if (folder / SELECTION_FILE).is_file()
                          else [])
    teacher, iterations = run_dir / BEFORE_DISTIL, []
    for k in range(1, n + 1):
        student = model if k == 1 else model_class(cfg).load(teacher, device=cfg.device)  # as scripts/distil.py
        target = run_dir / f"model_distil_{k}.zip"
        model, info, fresh = _distil_once(student, teacher, target, run_dir / (DISTIL_DIR if k == 1 else
                                                                              f"{DISTIL_DIR}_{k}"), cfg)
        if fresh and any(row["episode"] >= k for row in selection.rows):  # validations of models made again
            selection.rows = [row for row in selection.rows if row["episode"] < k]
            if selection.best is not None:
                copy_file(run_dir / f"model_distil_{selection.best['episode']}.zip", folder / SELECTED_MODEL)
        if not selection.validated(k):
            row = selection.validate(model, k)
            log.info("distillation iteration %d of %d: the actor alone escapes %.3f of the validation", k, n,
                     row["escape_rate"])
        iterations.append(info)
        teacher = target
    best = int(selection.best["episode"])
    copy_file(folder / SELECTED_MODEL, run_dir / "model.zip")
    log.info("expert iteration: iteration %d of %d kept as model.zip", best, n)
    return model_class(cfg).load(run_dir / "model.zip", device=cfg.device), {
        **iterations[best - 1], "wall_s": round(sum(i["wall_s"] for i in iterations), 2), "iterations": iterations,
        "selected_iteration": best, "validation": [dict(row) for row in selection.rows]}


def _distil_once(model, teacher_zip: Path, target: Path, progress: Path, cfg: TrainRun) -> tuple:
    """One distillation of ``teacher_zip``'s deployed policy into ``model``'s actor, resumable in ``progress``;
    the distilled model is saved as ``target``. Returns it, what the distillation did and whether it ran now (not
    found done). Rounds or a result of another teacher (a resume that trained further) are not reused."""
    from cep.runs.distil import distil_deployed

    done, stamp, teacher_sha = progress / "DONE.json", progress / "TEACHER.sha256", sha256_file(teacher_zip)
    if stamp.is_file() and stamp.read_text() != teacher_sha:
        shutil.rmtree(progress)
    if done.is_file() and target.is_file():
        record = json.loads(done.read_text())
        if record["model_sha256"] == sha256_file(target) and record.get("teacher_sha256", teacher_sha) == teacher_sha:
            return model_class(cfg).load(target, device=cfg.device), record["info"], False  # done before a stop
    progress.mkdir(parents=True, exist_ok=True)
    stamp.write_text(teacher_sha)
    teacher = model_class(cfg).load(teacher_zip, device=cfg.device)
    info = distil_deployed(model, teacher, cfg, progress)
    save_model(model, target)
    write_json({"info": info, "model_sha256": sha256_file(target), "teacher_sha256": teacher_sha}, done)
    for folder in progress.glob("round_*"):
        shutil.rmtree(folder, ignore_errors=True)
    log.info("distilled the deployed policy into the actor: %d rounds, %d labelled states, mse %.4f (%.0f s)",
             info["rounds"], info["states"], info["mse"], info["wall_s"])
    return model, info, True


def resolve_resume(cfg: TrainRun, overrides: list[str]) -> tuple[TrainRun, Path]:
    """For ``resume=<run>``: that run's saved config, with ``train.episodes`` from this command line if given.

    Any other override would be ignored, so it is refused; so is a budget below the checkpoint's episodes.
    """
    run_dir = Path(cfg.resume)
    try:
        old = load_run_config(run_dir)
    except ConfigError as err:
        raise ConfigError("resume", cfg.resume, f"{err.name}={err.value}: {err.allowed}") from None
    # a run stopped before its first checkpoint starts again from its config
    state = latest_checkpoint(run_dir)[1] if has_checkpoint(run_dir) else {"episodes": 0}
    episodes = old.train.episodes
    for item in overrides:
        key, _, value = item.partition("=")
        key = key.lstrip("+~")
        if key == "resume" or (key.startswith("hydra") and key != "hydra.run.dir"):
            continue
        if key == "train.episodes":
            episodes = cfg.train.episodes
            continue
        reason = ("resume= continues the run in its own folder" if key == "hydra.run.dir" else
                  "resume= continues the run with its saved config: only train.episodes may change")
        raise ConfigError(key, _typed(cfg, key, value), reason)
    if episodes < state["episodes"]:
        raise ConfigError("train.episodes", episodes, f"the run's checkpoint already holds {state['episodes']} "
                          f"episodes: give train.episodes >= {state['episodes']}")
    resumed = replace(old, train=replace(old.train, episodes=episodes), resume=str(run_dir))
    return resumed.check(), run_dir


def _typed(cfg, key: str, text: str):
    """The composed value of ``key`` (for a message), or the text of the override where it is not a leaf."""
    try:
        value = dotted_get(cfg, key)
    except AttributeError:
        return text
    return text if hasattr(value, "__dataclass_fields__") else value


def _prepare(cfg: TrainRun, overrides: list[str], multirun: bool):
    """The command line's start-up check (before Hydra starts): a resumed run's config, and its folder as
    Hydra's run folder, so that its log appends to the run's own train.log."""
    if cfg.resume is None:
        return cfg, []
    if multirun:
        raise ConfigError("resume", cfg.resume, "continues one run: it cannot be part of a multirun (-m)")
    cfg, run_dir = resolve_resume(cfg, overrides)
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    return cfg, [f"hydra.run.dir={quote_override(run_dir)}",
                 f"hydra.output_subdir={quote_override(f'.hydra/resume_{stamp}')}"]


def _task(cfg: TrainRun, hydra_cfg) -> float:
    run_dir = Path(hydra_cfg.runtime.output_dir)
    if cfg.resume:
        cfg, run_dir = resolve_resume(cfg, list(hydra_cfg.overrides.task))
    try:
        metrics = train(cfg, run_dir)
    except Interrupted as err:
        print(f"cep: {err}", file=sys.stderr)
        sys.exit(err.exit_code)
    return metrics["metrics"]["escape_rate"]


def check_command(overrides: list[str], multirun: bool = False) -> list[str]:
    """What ``python -m cep.train <overrides>`` checks before Hydra starts (ConfigError on a bad value)."""
    return precheck("train", overrides, multirun, _prepare)


def main() -> None:
    hydra_entry("train", _task, _prepare)


if __name__ == "__main__":
    main()
