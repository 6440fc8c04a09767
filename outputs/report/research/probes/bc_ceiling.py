"""Probe: how well can an actor network copy the planner from the actor's own observation? (DAgger)

Behaviour cloning of PFM (k_b = 10) on the observation SR2L's actor sees (the 72-ray state), with
DAgger: round 0 plays PFM, each later round plays the cloned net and labels every visited state with
PFM's action. Then the net alone plays the evaluation seeds beside PFM. If the copy falls well short of
PFM, an actor that outgrows its scaffold has to find what the observation lacks, not just the horizon.

python bc_ceiling.py HIDDEN ROUNDS EPISODES_PER_ROUND [EVAL_EPISODES [OBS]]   (e.g. 64 8 200 500 combined)

OBS ``combined`` (default): the env's observation, Eq. (state): per ray t_f (D_l + D_b) / 2, the two
sensors summed. ``separate``: D_l, D_b and t_f side by side (2 N_s + 1 inputs), what the sum hides.
"""
import json, sys, time
import numpy as np
import torch
from torch import nn

from cep.agents.planner import PotentialField
from cep.agents.policies import PlannerPolicy
from cep.runs.config import load_run_config
from dataclasses import replace
from cep.runs.episodes import run_episodes, seed_bank
from cep.runs.evaluate import summarise

torch.set_num_threads(1)
hidden, rounds, per_round = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
n_eval = int(sys.argv[4]) if len(sys.argv) > 4 else 300
obs_kind = sys.argv[5] if len(sys.argv) > 5 else "combined"
cfg = load_run_config("outputs/reproduce/sr2l_seed0")
planner = PotentialField(k_p=1.0, k_b=10.0)
train_cells = [(1.0, 1.0, 50), (1.5, 1.5, 30), (2.0, 2.0, 50), (1.0, 2.0, 30), (2.0, 1.0, 30)]
eval_cells = [(1.5, 1.5, 30), (1.0, 1.0, 50), (2.0, 2.0, 50), (1.0, 1.0, 10)]


def kwargs(v, r, m):
    return replace(cfg, pursuers=int(m), speed_ratio=v, sensing_ratio=r).env_kwargs()


def features(obs, envs):
    if obs_kind == "combined":
        return obs
    return np.stack([np.concatenate([e.lidar_levels, e.boundary_levels, [(1 - e.t / e.t_max) / 2]]) for e in envs]
                    ).astype(np.float32)


net = nn.Sequential(nn.Linear(72 if obs_kind == "combined" else 145, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, 2), nn.Tanh())


class Cloned:
    label = "bc"

    def __init__(self, record=None):
        self.record = record

    def act(self, obs, envs):
        with torch.no_grad():
            x = features(obs, envs)
            a = net(torch.as_tensor(x, dtype=torch.float32)).numpy()
        if self.record is not None:
            self.record[0].append(x.copy())
            self.record[1].append(np.stack([planner.action(e.sensed) for e in envs]))
        return a, None


class Labelled(PlannerPolicy):
    def __init__(self, record):
        super().__init__(planner)
        self.record = record

    def act(self, obs, envs):
        a, _ = super().act(obs, envs)
        self.record[0].append(features(obs, envs).copy()); self.record[1].append(a)
        return a, None


X, Y = [], []
opt = torch.optim.Adam(net.parameters(), lr=1e-3)
seed = 3_000_000
t0 = time.time()
for rnd in range(rounds):
    rec = ([], [])
    for i, cell in enumerate(train_cells):
        n = per_round // len(train_cells)
        run_episodes(kwargs(*cell), Labelled(rec) if rnd == 0 else Cloned(rec), seed_bank(seed, n))
        seed += n
    X.append(np.concatenate(rec[0])); Y.append(np.concatenate(rec[1]))
    x, y = torch.as_tensor(np.concatenate(X)), torch.as_tensor(np.concatenate(Y), dtype=torch.float32)
    for epoch in range(40):  # 30 epochs at lr 1e-3, then 10 at 1e-4 so the reported fit has settled
        for group in opt.param_groups:
            group["lr"] = 1e-3 if epoch < 30 else 1e-4
        perm = torch.randperm(len(x))
        for b in range(0, len(x), 256):
            idx = perm[b:b + 256]
            loss = ((net(x[idx]) - y[idx]) ** 2).sum(1).mean()
            opt.zero_grad(); loss.backward(); opt.step()
    with torch.no_grad():
        full = ((net(x) - y) ** 2).sum(1).mean().item()
    print(f"round {rnd}: {len(x):,} labelled states, mse {full:.4f} ({time.time() - t0:.0f} s)", flush=True)

out = {}
for cell in eval_cells:
    seeds = seed_bank(1_000_000, n_eval)
    bc = summarise(run_episodes(kwargs(*cell), Cloned(), seeds))
    pf = summarise(run_episodes(kwargs(*cell), PlannerPolicy(planner), seeds))
    out[str(cell)] = {"bc": bc["escape_rate"], "pfm": pf["escape_rate"]}
    print(f"{cell}: cloned net {100 * bc['escape_rate']:.1f}% vs PFM {100 * pf['escape_rate']:.1f}% "
          f"(time {bc['mean_escape_steps']:.1f} vs {pf['mean_escape_steps']:.1f})", flush=True)
print(json.dumps({"obs": obs_kind, "hidden": hidden, "rounds": rounds, "per_round": per_round, "eval": out}))
