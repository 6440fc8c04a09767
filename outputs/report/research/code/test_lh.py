"""Quick checks of research/lh.py (python -m pytest research/test_lh.py -q)."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from research import lh as L  # noqa: E402


def test_horizon_penalty_is_the_regret_of_standing_still():
    # gamma = 1: sum_{k=t+1}^{T} (1 - k/T)/2 * Ve * dt
    t, T = 100, 300
    expected = sum((1 - k / T) / 2 for k in range(t + 1, T + 1)) * 15 * 0.1
    assert abs(L.horizon_penalty(t, 1.0, T, 15, 0.1) - expected) < 1e-9
    assert L.horizon_penalty(T, 0.95, T, 15, 0.1) == 0.0
    # decreasing in t: a capture is never better than waiting for the time-out
    p = [L.horizon_penalty(t, 0.95, T, 15, 0.1) for t in range(0, T + 1, 10)]
    assert all(a >= b for a, b in zip(p, p[1:]))


def test_cell_mixture_unwrapped_is_the_current_cell():
    kws = [L.cell_kwargs(*c) for c in L.ALL_CELLS]
    env = L.CellMixture(kws, seed=3)
    seen = set()
    env.reset(seed=3)
    for _ in range(60):
        u = env.unwrapped
        seen.add((u.n_pursuers, round(u.pursuer_speed_range[1], 3), u.evader_sensing_radius))
        assert u is env.cells[env.cell_index].unwrapped
        env.reset()
    assert len(seen) > 10


def test_deployed_policy_counts_takeovers():
    class Still:  # an actor that never moves: the planner predicts better almost everywhere
        def predict(self, obs, deterministic=True):
            return np.zeros((len(obs), 2), dtype=np.float32), None

    pol = L.DeployedSR2L(Still())
    eps = L.play(L.cell_kwargs(1.5, 1.5, 30), pol, list(range(1_000_000, 1_000_010)))
    assert 0.5 < pol.takeover_rate < 1.0  # standing still is within beta of the planner's estimate at times
    assert len(eps) == 10


def test_capture_penalty_wrapper_adds_on_capture_only():
    import gymnasium as gym

    import cep

    env = L.CapturePenalty(gym.make(cep.ENV_ID, **L.cell_kwargs(1, 1, 50)), lambda t: 1000.0)
    env.reset(seed=1)
    while True:
        _, r, term, trunc, info = env.step(np.zeros(2, dtype=np.float32))
        assert (r < -500) == info["captured"]
        if term or trunc:
            break
