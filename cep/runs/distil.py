"""The deployed policy copied into the actor after training (``train.distil_rounds``, beyond the paper): DAgger.

SR2L deployed (the actor's action, the planner's where the comparator prefers it) escapes at least as often as PFM in
every Table 1 cell; its actor alone does not (docs/results/actor-alone.md). After SAC training the run's deployed policy
becomes a fixed teacher (a frozen copy of the trained model), or a planner does (``train.distil_teacher``: the oracle,
say, which sees the true simulator while the actor it teaches sees what the evader senses). Round 0 plays the teacher,
each later round the actor alone (deterministic), and every visited state is labelled with the teacher's action there,
so the labels cover the states the actor reaches by itself (DAgger, Ross et al. 2011). After each round the actor's
deterministic action tanh(mu(s)) is fitted to all labels so far (``train.distil_loss``, :func:`action_loss`; Adam,
``train.distil_epochs`` passes in batches of ``agent.sac.batch_size``; the states a correcting teacher corrected weigh
``train.distil_corrected_weight`` labels each). The episodes play the training cells (``train.cells``) on a seed
bank of their own (``train.distil_seed + k``), each episode's cell drawn with the run's seed. Only the actor's mean
changes: its log-std, the critics, the scaffold and the replay buffer stay as trained.
"""

from __future__ import annotations

import logging
import shutil
import time
from pathlib import Path

import numpy as np

from cep.agents.policies import DeployedSR2L, PlannerPolicy, deterministic_actions
from cep.runs.config import TrainRun
from cep.runs.config_error import ConfigError
from cep.runs.episodes import run_episodes, seed_bank
from cep.runs.paper import cells_env_kwargs
from cep.runs.records import BrokenFolder, read_manifest, seal_folder

log = logging.getLogger("cep.train")


class Labeller:
    """A policy for :func:`run_episodes` that plays the teacher or the student and records, for every state it is
    asked about, the observation and the teacher's action there."""

    label = "distil"
    #: the episodes labelled in lockstep: the labels are stored in the order the steps are played, and the fit's
    #: batches follow that order, so the distillation fixes it rather than take eval.batch
    batch = 64

    def __init__(self, teacher, student, play_teacher: bool):
        self.teacher, self.student, self.play_teacher = teacher, student, play_teacher
        self.observations: list[np.ndarray] = []
        self.labels: list[np.ndarray] = []
        #: a correcting teacher's flags of the labels it corrected (its act's second value); None for any other
        self.corrected: list[np.ndarray] | None = [] if getattr(teacher, "corrects_actor", False) else None

    def act(self, obs, envs):
        label, info = self.teacher.act(obs, envs)
        self.observations.append(obs.copy())
        self.labels.append(label)
        if self.corrected is not None:
            flags = np.asarray(info, dtype=bool)
            if flags.shape != (len(obs),):
                raise ValueError(f"a correcting teacher flags each of the {len(obs)} states it is asked about: "
                                 f"its act returned flags of shape {flags.shape}")
            self.corrected.append(flags)
        return (label if self.play_teacher else deterministic_actions(self.student, obs)), None


def actor_mean(actor, obs):
    """tanh(mu(s)), the SB3 SAC actor's deterministic action in [-1, 1] (with gradients)."""
    import torch

    return torch.tanh(actor.mu(actor.latent_pi(actor.extract_features(obs, actor.features_extractor))))


def action_loss(pred, target, kind: str):
    """Per state, how far the actor's action ``pred`` is from the teacher's ``target`` (both in [-1, 1]^2).

    ``mse``: the squared error. ``direction``: the squared error of the unit directions plus that of the speeds
    (the norms clipped to 1, as the env clips the velocity command, Eqs. (3-4)); where the labels of similar states
    point different ways the squared error's best fit is their mean, a shorter vector, so a slower evader than
    either label, while this one keeps the speed."""
    import torch

    if kind == "mse":
        return ((pred - target) ** 2).sum(1)
    pred_norm, target_norm = pred.norm(dim=1, keepdim=True), target.norm(dim=1, keepdim=True)
    direction = pred / pred_norm.clamp_min(1e-6) - target / target_norm.clamp_min(1e-6)
    speed = torch.clamp(pred_norm, max=1.0) - torch.clamp(target_norm, max=1.0)
    return (direction ** 2).sum(1) + (speed ** 2).sum(1)


def state_weights(corrected: list, weight: float, device):
    """Each label's weight in the fit (``train.distil_corrected_weight``): ``weight`` where a correcting teacher
    corrected it, 1 elsewhere (as if each were labelled ``weight`` times in its batch); None (a plain mean) for a
    weight of 1. The config allows no other weight for a teacher that does not correct."""
    import torch

    if weight == 1.0:
        return None
    if any(flags is None for flags in corrected):  # rounds sealed by a teacher that did not flag its corrections
        raise ConfigError("train.distil_corrected_weight", weight, "weighs the states a correcting teacher flagged: "
                          "a round of this distillation holds no flags (sealed by another teacher)")
    return torch.as_tensor(np.where(np.concatenate(corrected), weight, 1.0), dtype=torch.float32, device=device)


def planner_teacher(planner, teacher):
    """A planner as a distillation's teacher: one that corrects an actor (the anchored oracle) bound to ``teacher``'s
    (the frozen model's) actor, any other playing as it plays alone."""
    if getattr(planner, "corrects_actor", False):
        return planner.policy(lambda obs: deterministic_actions(teacher, obs))
    return PlannerPolicy(planner)


def distil_deployed(student, teacher, cfg: TrainRun, progress: Path | None = None) -> dict:
    """Fit ``student``'s actor (an SR2L model, changed in place) to ``teacher``'s deployed policy over
    ``cfg.train.distil_rounds`` DAgger rounds; returns what it did: the labelled states and the fit's mean squared
    error (summed over the action's two components) in all, and per round before and after its fit; wall time.

    ``progress``: a folder where each completed round is sealed (its labels, the actor and the fit's state after
    it, :class:`Round`); a call that finds rounds there goes on after the last one, as the uninterrupted call would.
    """
    import torch

    start, train = time.perf_counter(), cfg.train
    teacher_policy = DeployedSR2L(teacher) if train.distil_teacher == "deployed" else planner_teacher(
        train.teacher_planner(), teacher)
    actor, policy = student.policy.actor, student.policy
    cells = cells_env_kwargs(cfg, train.cells)
    draw = np.random.default_rng(cfg.seed)  # each episode's cell
    batches = torch.Generator().manual_seed(cfg.seed)  # the fit's batches
    optimizer = torch.optim.Adam([*actor.latent_pi.parameters(), *actor.mu.parameters()], lr=train.distil_lr)
    observations, labels, flags, next_seed, rounds, walls = [], [], [], train.distil_seed, [], []
    for done in completed_rounds(progress):
        observations.append(done.observations)
        labels.append(done.labels)
        flags.append(done.corrected)
        next_seed, rounds, walls = done.restore(actor, optimizer, draw, batches)

    def fit_error(x, y) -> float:
        with torch.no_grad():
            return float(((actor_mean(actor, x) - y) ** 2).sum(1).mean())

    for round_ in range(len(rounds), train.distil_rounds):
        round_start = time.perf_counter()
        labeller = Labeller(teacher_policy, student, play_teacher=round_ == 0)
        drawn = draw.integers(0, len(cells), train.distil_episodes)
        for c, env_kwargs in enumerate(cells):  # one batch of envs per cell
            n = int((drawn == c).sum())
            if n:
                run_episodes(env_kwargs, labeller, seed_bank(next_seed, n))
                next_seed += n
        observations.append(np.concatenate(labeller.observations))
        labels.append(np.concatenate(labeller.labels))
        flags.append(None if labeller.corrected is None else np.concatenate(labeller.corrected))
        x = torch.as_tensor(np.concatenate(observations), device=student.device)
        y = torch.as_tensor(policy.scale_action(np.concatenate(labels)), dtype=torch.float32, device=student.device)
        weight = state_weights(flags, train.distil_corrected_weight, student.device)
        before = fit_error(x, y)
        for _ in range(train.distil_epochs):
            order = torch.randperm(len(x), generator=batches).to(student.device)
            for first in range(0, len(x), cfg.agent.sac.batch_size):
                idx = order[first:first + cfg.agent.sac.batch_size]
                loss = action_loss(actor_mean(actor, x[idx]), y[idx], train.distil_loss)
                loss = loss.mean() if weight is None else (loss * weight[idx]).mean()
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
        rounds.append({"states": len(x), "mse_before": round(before, 6), "mse": round(fit_error(x, y), 6)})
        if flags[-1] is not None:  # a correcting teacher: the round's labels it corrected
            rounds[-1]["corrected"] = int(flags[-1].sum())
        walls.append(round(time.perf_counter() - round_start, 2))
        if progress is not None:
            Round(round_, observations[-1], labels[-1], flags[-1]).seal(progress, actor, optimizer, draw,
                                                                             batches, next_seed, rounds, walls)
            log.info("distillation: round %d of %d sealed (%d labelled states)", round_ + 1, train.distil_rounds,
                     len(x))
    corrected = [r["corrected"] for r in rounds if "corrected" in r]
    return {"rounds": train.distil_rounds, "states": rounds[-1]["states"] if rounds else 0,
            "mse": rounds[-1]["mse"] if rounds else None, "per_round": rounds, "rounds_wall_s": walls,
            "wall_s": round(sum(walls), 2), "segment_wall_s": round(time.perf_counter() - start, 2),
            **({"corrected_states": sum(corrected)} if corrected else {})}


class Round:
    """One completed DAgger round as sealed on disk (``<progress>/round_<k>/``, :func:`cep.runs.records.seal_folder`):
    its labelled states, and the actor, the fit's optimizer, the cell draw's and the batches' generators, the next
    seed and the per-round records after it."""

    LABELS, STATE = "labels.npz", "state.pt"

    def __init__(self, index: int, observations: np.ndarray, labels: np.ndarray, corrected: np.ndarray | None = None,
                 folder: Path | None = None):
        self.index, self.observations, self.labels, self.folder = index, observations, labels, folder
        self.corrected = corrected  # a correcting teacher's flags of its corrected labels; None for any other

    def seal(self, progress: Path, actor, optimizer, draw, batches, next_seed: int, rounds: list[dict],
             walls: list[float]) -> Path:
        import torch

        progress.mkdir(parents=True, exist_ok=True)
        tmp = progress / f".round_{self.index}.partial"
        if tmp.exists():
            shutil.rmtree(tmp)
        tmp.mkdir()
        flags = {} if self.corrected is None else {"corrected": self.corrected}
        np.savez(tmp / self.LABELS, observations=self.observations, labels=self.labels, **flags)
        torch.save({"latent_pi": actor.latent_pi.state_dict(), "mu": actor.mu.state_dict(),
                    "optimizer": optimizer.state_dict(), "draw": draw.bit_generator.state,
                    "batches": batches.get_state(), "next_seed": next_seed, "rounds": rounds, "walls": walls},
                   tmp / self.STATE)
        return seal_folder(tmp, progress / f"round_{self.index}", (self.LABELS, self.STATE), round=self.index)

    def restore(self, actor, optimizer, draw, batches) -> tuple[int, list[dict], list[float]]:
        """Put the actor and the fit's state back as they were after this round; (next seed, per-round records,
        per-round wall times)."""
        import torch

        state = torch.load(self.folder / self.STATE, weights_only=False)  # written by seal(), not a foreign file
        actor.latent_pi.load_state_dict(state["latent_pi"])
        actor.mu.load_state_dict(state["mu"])
        optimizer.load_state_dict(state["optimizer"])
        draw.bit_generator.state = state["draw"]
        batches.set_state(state["batches"])
        return state["next_seed"], state["rounds"], state["walls"]


def completed_rounds(progress: Path | None) -> list[Round]:
    """The rounds sealed in ``progress``, from round 0 up to the first that is missing or broken (a round broken
    by a crash is played again)."""
    out = []
    while progress is not None:
        folder = progress / f"round_{len(out)}"
        try:
            read_manifest(folder)
        except BrokenFolder:
            break
        with np.load(folder / Round.LABELS) as saved:
            out.append(Round(len(out), saved["observations"], saved["labels"],
                             saved["corrected"] if "corrected" in saved.files else None, folder))
    return out
