"""Probe: what counterfactual reflection costs per SR2L step (K = 0 vs 4), warm-up steps (no gradient step).

    python outputs/report/research/probes/counterfactual_cost.py
Measured 2026-12-15 00:52 (load average 0.9, 2 cores): K = 4 adds 64.4 us a step (counterfactual_seconds / steps).
"""
import time

import gymnasium as gym
import torch
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import cep
from cep.agents.sr2l import SR2L, Scaffold

torch.set_num_threads(1)
for k in (0, 4):
    venv = DummyVecEnv([lambda: Monitor(gym.make(cep.ENV_ID, n_pursuers=30))])
    venv.seed(0)
    model = SR2L("MlpPolicy", venv, scaffold=Scaffold(counterfactuals=k), learning_starts=3000, buffer_size=10000,
                 seed=0)
    start = time.perf_counter()
    model.learn(2000)
    wall = time.perf_counter() - start
    print(f"K={k}: {wall:.2f} s for 2000 steps; counterfactuals {1e6 * model.counterfactual_seconds / 2000:.1f} us/step")
