"""Probe: per-step reward of deployed SR2L vs PFM in one cell, split by who acted and by the number of sensed pursuers."""
import sys
from dataclasses import replace
import gymnasium as gym, numpy as np, torch
import cep
from cep.agents.policies import DeployedSR2L, PlannerPolicy
from cep.agents.sr2l import SR2L
from cep.agents.planner import PotentialField
from cep.runs.config import load_run_config
from cep.sim.reward import predict_reward

torch.set_num_threads(1)
run = sys.argv[1]; v, r, m = (float(x) for x in sys.argv[2].split(",")); n = int(sys.argv[3])
cfg = load_run_config(run)
kw = replace(cfg, pursuers=int(m), speed_ratio=v, sensing_ratio=r).env_kwargs()
model = SR2L.load(f"{run}/model.zip", device="cpu")
for pol in (PlannerPolicy(PotentialField()), DeployedSR2L(model)):
    env = gym.make(cep.ENV_ID, **kw); sim = env.unwrapped
    rows = []  # (m sensed, planner acted, reward, predicted reward of executed, episode)
    per_ep = []
    for k in range(n):
        obs, _ = env.reset(seed=1_000_000 + k); tot = 0; steps = 0
        while True:
            a, take = pol.act(obs[None], [sim])
            s = sim.sensed
            pred = predict_reward(s, a[0], sim.boundary, sim.reward_params)
            obs, rew, term, trunc, info = env.step(a[0])
            rows.append((len(s.pursuer_positions), -1 if take is None else int(take[0]), rew, pred, k)); tot += rew; steps += 1
            if term or trunc: break
        per_ep.append(tot / steps)
    a = np.array(rows)
    print(pol.label, "reward/step (episode mean)", np.mean(per_ep), "(step mean)", a[:, 2].mean(), "steps", len(a))
    print("  share of steps with m sensed 0/1/2/3+:", [round(float(np.mean(a[:, 0] == i)), 3) for i in (0, 1, 2)], round(float(np.mean(a[:, 0] >= 3)), 3))
    for i in (0, 1, 2, 3):
        sel = a[:, 0] == i if i < 3 else a[:, 0] >= 3
        print(f"  m={i}{'+' if i == 3 else ''}: mean reward {a[sel, 2].mean():.4f}  predicted {a[sel, 3].mean():.4f}  n={sel.sum()}")
    if a[0, 1] >= 0:
        for t in (0, 1):
            sel = a[:, 1] == t
            print(f"  {'planner' if t else 'actor'} steps: share {sel.mean():.3f} mean reward {a[sel, 2].mean():.4f} predicted {a[sel, 3].mean():.4f} m mean {a[sel, 0].mean():.2f}")
