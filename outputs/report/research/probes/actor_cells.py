"""Probe: a trained run's actor alone (and deployed, for SR2L) beside PFM on a few cells. RUN N [CELL ...]

CELL is V',R',pursuers (default: the four cells of bc_ceiling.py); N paired episodes a cell (seeds 1,000,000 + k).
"""
import json, sys
from dataclasses import replace
import torch
from cep.agents.policies import PlannerPolicy, load_policy
from cep.runs.config import load_run_config
from cep.runs.episodes import run_episodes, seed_bank
from cep.runs.evaluate import summarise

torch.set_num_threads(1)
run, n = sys.argv[1], int(sys.argv[2])
cells = [tuple(float(x) for x in c.split(",")) for c in sys.argv[3:]] or [
    (1.5, 1.5, 30), (1.0, 1.0, 50), (2.0, 2.0, 50), (1.0, 1.0, 10)]
cfg = load_run_config(run)
policies = {"actor": load_policy(run, "actor"), "deployed": load_policy(run, "deployed"),
            "pfm": PlannerPolicy(cfg.agent.planner.build())}
out = {}
for v, r, m in cells:
    kw = replace(cfg, pursuers=int(m), speed_ratio=v, sensing_ratio=r).env_kwargs()
    row = {name: summarise(run_episodes(kw, p, seed_bank(1_000_000, n)))["escape_rate"] for name, p in policies.items()}
    out[f"{v:g},{r:g},{int(m)}"] = row
    print(f"{v:g},{r:g},{int(m)}: " + "  ".join(f"{k} {100 * x:.1f}" for k, x in row.items()), flush=True)
print(json.dumps({"run": run, "episodes": n, "escape": out}))
