"""Probe: a trained SR2L run deployed with agent.scaffold.lookahead = H (deployment only). RUN H [BETA] [CELL...|all]

Counts against the PFM sweep in $PFM (default: the committed outputs/reproduce/table1/pfm).
"""
import json, os, sys, time
from dataclasses import replace
import torch
from cep.agents.policies import DeployedSR2L
from cep.agents.sr2l import SR2L
from cep.analysis.report import collect_cells, table1_rows, table1_counts
from cep.runs.config import load_run_config
from cep.runs.episodes import run_episodes, seed_bank
from cep.runs.evaluate import summarise
from cep.runs.paper import paper_table1

torch.set_num_threads(1)
run, H = sys.argv[1], int(sys.argv[2]); beta = float(sys.argv[3]) if len(sys.argv) > 3 else None
cells = [tuple(float(x) for x in c.split(",")) for c in sys.argv[4:] if c != "all"] or list(paper_table1())
cfg = load_run_config(run)
model = SR2L.load(f"{run}/model.zip", device="cpu")
model.scaffold = replace(model.scaffold, lookahead=H, **({} if beta is None else {"beta": beta})).check()
out = {}
for v, r, m in cells:
    kw = replace(cfg, pursuers=int(m), speed_ratio=v, sensing_ratio=r).env_kwargs()
    t0 = time.time()
    s = summarise(run_episodes(kw, DeployedSR2L(model), seed_bank(1_000_000, 1000)))
    out[(v, r, int(m))] = {"metrics": s}
    print(f"{v:g},{r:g},{int(m)} H={H} beta={model.scaffold.beta:g}: escape {100 * s['escape_rate']:.1f} capture {100 * s['capture_rate']:.1f} "
          f"timeout {100 * s['timeout_rate']:.1f} time {s['mean_escape_steps']:.1f} reward/step {s['mean_reward_per_step']:.4f} "
          f"takeover {100 * s['mean_takeover_rate']:.1f} ({time.time() - t0:.0f} s)", flush=True)
if len(out) == 25:
    rows = table1_rows({"sr2l": out, "pfm": collect_cells(os.environ.get("PFM", "outputs/reproduce/table1/pfm"))})
    print("COUNTS", json.dumps(table1_counts(rows, "sr2l")))
