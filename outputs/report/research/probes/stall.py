"""Probe: what the deployed SR2L time-outs look like, and a stall rule (actor acts when d_b made no progress
over the last k steps). python stall.py RUN K FRACTION CELL..."""
import json, sys
from dataclasses import replace
import numpy as np, torch
from cep.agents.policies import DeployedSR2L
from cep.agents.sr2l import SR2L
from cep.runs.config import load_run_config
from cep.runs.episodes import run_episodes, seed_bank
from cep.runs.evaluate import summarise

torch.set_num_threads(1)
run, k, frac = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
cells = [tuple(float(x) for x in c.split(",")) for c in sys.argv[4:]]
cfg = load_run_config(run)
model = SR2L.load(f"{run}/model.zip", device="cpu")

class Stall(DeployedSR2L):
    label = "sr2l"
    def __init__(self, model, k, frac):
        super().__init__(model); self.k, self.frac, self.hist = k, frac, {}
    def act(self, obs, envs):
        executed, takeover = super().act(obs, envs)
        if self.k == 0:
            return executed, takeover
        actor = self.model.predict(obs, deterministic=True)[0]
        for i, env in enumerate(envs):
            s = env.sensed
            h = self.hist.get(id(env))
            if h is None or s.t == 0:
                h = self.hist[id(env)] = []
            h.append(s.boundary_distance)
            if len(h) > self.k:
                progress = h[-1 - self.k] - h[-1]
                if progress < self.frac * env.reward_params.evader_max_speed * env.reward_params.dt * self.k and takeover[i]:
                    executed[i], takeover[i] = actor[i], False
        return executed, takeover

for v, r, m in cells:
    kw = replace(cfg, pursuers=int(m), speed_ratio=v, sensing_ratio=r).env_kwargs()
    s = summarise(run_episodes(kw, Stall(model, k, frac), seed_bank(1_000_000, 1000)))
    print(f"{v},{r},{int(m)} k={k} frac={frac}: escape {100 * s['escape_rate']:.1f} capture {100 * s['capture_rate']:.1f} "
          f"timeout {100 * s['timeout_rate']:.1f} time {s['mean_escape_steps']:.1f} "
          f"reward/step {s['mean_reward_per_step']:.4f} takeover {100 * s['mean_takeover_rate']:.1f}", flush=True)
