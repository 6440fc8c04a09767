"""Probe: after training, copy the run's deployed policy (actor + scaffold) into its actor by DAgger. RUN OUT ROUNDS N

The deployed SR2L policy is at or above PFM in every Table 1 cell; its actor alone is not. Training distils the
scaffold into the actor one SAC update at a time, on the actions of the training policy. Here the trained run's
deployed policy is a fixed teacher: round 0 plays the teacher, each later round plays the student (a copy of the
actor, fine-tuned) and labels every visited state with the teacher's action there (the teacher's own actor's action,
replaced by the planner's where the comparator says so). The student is fitted on all labels so far. N episodes a
round, each in a Table 1 cell drawn per episode (seeds 4,000,000 + k, apart from the evaluation's 1,000,000 + k).
The student is saved as OUT/model.zip with the run's config, for ``python -m cep.evaluate model=OUT
eval.policy=actor``.

python distil_deployed.py RUN OUT ROUNDS N [EPOCHS [LR]]     (e.g. 4 500 10 1e-4)
"""
import json, shutil, sys, time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from cep.agents.policies import DeployedSR2L
from cep.agents.sr2l import SR2L
from cep.runs.config import load_run_config
from cep.runs.episodes import run_episodes, seed_bank

torch.set_num_threads(1)
run, out, rounds, per_round = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
epochs = int(sys.argv[5]) if len(sys.argv) > 5 else 10
lr = float(sys.argv[6]) if len(sys.argv) > 6 else 1e-4
cfg = load_run_config(run)
teacher_model = SR2L.load(run / "model.zip", device="cpu")
student = SR2L.load(run / "model.zip", device="cpu")
teacher = DeployedSR2L(teacher_model)
actor = student.policy.actor
PURSUERS, RATIOS = (10, 20, 30, 40, 50), ((1.0, 1.0), (1.0, 2.0), (1.5, 1.5), (2.0, 1.0), (2.0, 2.0))


def student_mu(x: torch.Tensor) -> torch.Tensor:
    """The student's deterministic action in [-1, 1] (the env's action space): tanh of the actor's mean."""
    return torch.tanh(actor.mu(actor.latent_pi(actor.extract_features(x, actor.features_extractor))))


class Recorder:
    """Plays the teacher (round 0) or the student; labels each visited state with the teacher's action."""

    label = "dagger"

    def __init__(self, play_teacher: bool, record: list):
        self.play_teacher, self.record = play_teacher, record

    def act(self, obs, envs):
        label, _ = teacher.act(obs, envs)
        self.record.append((obs.copy(), label.copy()))
        if self.play_teacher:
            return label, None
        with torch.no_grad():
            return student_mu(torch.as_tensor(obs)).numpy(), None


rng = np.random.default_rng(0)
opt = torch.optim.Adam(list(actor.latent_pi.parameters()) + list(actor.mu.parameters()), lr=lr)
X, Y, seed, t0 = [], [], 4_000_000, time.time()
for rnd in range(rounds):
    record = []
    cells = rng.integers(0, 25, per_round)
    for c in range(25):  # the round's episodes grouped by cell: one env batch per cell
        n = int((cells == c).sum())
        if n:
            v, r = RATIOS[c // 5]
            kw = replace(cfg, pursuers=PURSUERS[c % 5], speed_ratio=v, sensing_ratio=r).env_kwargs()
            run_episodes(kw, Recorder(rnd == 0, record), seed_bank(seed, n))
            seed += n
    X.append(np.concatenate([o for o, _ in record])); Y.append(np.concatenate([a for _, a in record]))
    x, y = torch.as_tensor(np.concatenate(X)), torch.as_tensor(np.concatenate(Y), dtype=torch.float32)
    for epoch in range(epochs):
        perm = torch.randperm(len(x))
        for b in range(0, len(x), 256):
            idx = perm[b:b + 256]
            loss = ((student_mu(x[idx]) - y[idx]) ** 2).sum(1).mean()
            opt.zero_grad(); loss.backward(); opt.step()
    with torch.no_grad():
        mse = ((student_mu(x) - y) ** 2).sum(1).mean().item()
    print(f"round {rnd}: {len(x):,} labelled states, mse {mse:.4f} ({time.time() - t0:.0f} s)", flush=True)

out.mkdir(parents=True, exist_ok=True)
student.save(out / "model.zip")
shutil.copy(run / "config.yaml", out / "config.yaml")
print(json.dumps({"run": str(run), "out": str(out), "rounds": rounds, "per_round": per_round, "epochs": epochs,
                  "lr": lr, "states": int(len(x)), "mse": mse, "wall_s": round(time.time() - t0)}))
