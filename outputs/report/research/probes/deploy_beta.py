"""Probe: the deployed policy of a trained SR2L run with another beta at deployment only (1000 paired episodes).

    python outputs/report/research/probes/deploy_beta.py RUN_DIR BETA [BETA ...]
"""
import json
import sys
from dataclasses import replace

import torch

from cep.agents.policies import DeployedSR2L
from cep.agents.sr2l import SR2L
from cep.runs.config import load_run_config
from cep.runs.episodes import run_episodes, seed_bank
from cep.runs.evaluate import summarise

torch.set_num_threads(1)
run, betas = sys.argv[1], [float(b) for b in sys.argv[2:]]
cfg = load_run_config(run)
model = SR2L.load(f"{run}/model.zip", device="cpu")
out = {}
for v, r, m in [(1.5, 1.5, 30), (2.0, 2.0, 40), (1.0, 1.0, 10), (1.0, 2.0, 20), (1.0, 1.0, 20)]:
    kw = replace(cfg, pursuers=m, speed_ratio=v, sensing_ratio=r).env_kwargs()
    for beta in betas:
        model.scaffold = replace(model.scaffold, beta=beta)
        s = summarise(run_episodes(kw, DeployedSR2L(model), seed_bank(1_000_000, 1000)))
        out[f"{v},{r},{m} beta={beta:g}"] = s
        print(f"{v},{r},{m} beta={beta:g}: escape {100 * s['escape_rate']:.1f} capture {100 * s['capture_rate']:.1f} "
              f"timeout {100 * s['timeout_rate']:.1f} time {s['mean_escape_steps']:.1f} "
              f"reward/step {s['mean_reward_per_step']:.4f} takeover {100 * s['mean_takeover_rate']:.1f}", flush=True)
print(json.dumps(out))
