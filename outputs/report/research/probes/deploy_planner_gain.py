"""Probe: PFM and SR2L deployed with other planner gains. RUN KB BETA H CELL..."""
import sys, time
from dataclasses import replace
import torch
from cep.agents.policies import DeployedSR2L, PlannerPolicy
from cep.agents.sr2l import SR2L
from cep.agents.planner import PotentialField
from cep.runs.config import load_run_config
from cep.runs.episodes import run_episodes, seed_bank
from cep.runs.evaluate import summarise
torch.set_num_threads(1)
run, kb, beta, H = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
cells = [tuple(float(x) for x in c.split(",")) for c in sys.argv[5:]]
cfg = load_run_config(run)
model = SR2L.load(f"{run}/model.zip", device="cpu")
model.scaffold = replace(model.scaffold, lookahead=H, beta=beta).check()
model.planner = PotentialField(1.0, kb)
for v, r, m in cells:
    kw = replace(cfg, pursuers=int(m), speed_ratio=v, sensing_ratio=r).env_kwargs()
    for pol in (PlannerPolicy(PotentialField(1.0, kb)), DeployedSR2L(model)):
        s = summarise(run_episodes(kw, pol, seed_bank(1_000_000, 1000)))
        print(f"{v:g},{r:g},{int(m)} {pol.label} k_b={kb:g} beta={beta:g} H={H}: escape {100 * s['escape_rate']:.1f} capture {100 * s['capture_rate']:.1f} "
              f"timeout {100 * s['timeout_rate']:.1f} time {s['mean_escape_steps']:.1f} reward/step {s['mean_reward_per_step']:.4f}", flush=True)
