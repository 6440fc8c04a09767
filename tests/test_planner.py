import math

import numpy as np
import pytest

from cep.agents.planner import PotentialField
from cep.sim.types import Sensed


def sensed(evader, pursuers=(), boundary_point=(100.0, 0.0)):
    p = np.array(pursuers, dtype=float).reshape(-1, 2)
    return Sensed(0, np.array(evader, float), p, np.zeros_like(p), 0.0, np.array(boundary_point, float))


def test_net_force_by_hand():
    pf = PotentialField(k_p=2.0, k_b=50.0)
    # boundary 50 m east: 50 / 50^2 = 0.02 east; pursuer 5 m north: 2 / 25 = 0.08 south
    f = pf.force(sensed([50.0, 0.0], [[50.0, 5.0]]))
    np.testing.assert_allclose(f, [0.02, -0.08], rtol=1e-12)
    a = pf.action(sensed([50.0, 0.0], [[50.0, 5.0]]))
    np.testing.assert_allclose(a, np.array([0.02, -0.08]) / math.hypot(0.02, 0.08), rtol=1e-6)
    assert a.dtype == np.float32 and np.hypot(*a) == pytest.approx(1.0, abs=1e-6)


def test_without_pursuers_it_heads_for_the_nearest_boundary_point():
    a = PotentialField().action(sensed([0.0, 30.0], boundary_point=(0.0, 100.0)))
    np.testing.assert_allclose(a, [0.0, 1.0], atol=1e-7)


def test_bad_gains_are_refused():
    with pytest.raises(ValueError, match="k_p=-1.0: must be a finite number >= 0"):
        PotentialField(k_p=-1.0)
    with pytest.raises(ValueError, match="k_b"):
        PotentialField(k_b=math.nan)


def test_planner_escapes_an_empty_rect200_from_every_start(make_env):
    env = make_env(n_pursuers=0)
    pf = PotentialField()
    for seed in range(10):
        _, _ = env.reset(seed=seed)
        start = env.unwrapped.evader_position.copy()
        d_b = env.unwrapped.sensed.boundary_distance
        for step in range(1, 301):
            _, _, terminated, truncated, info = env.step(pf.action(env.unwrapped.sensed))
            if terminated or truncated:
                break
        assert info["is_success"], f"seed {seed} from {start}"
        assert step == math.floor(d_b / 1.5) + 1  # straight to the nearest point at full speed


def test_planner_uses_only_sensed_pursuers(make_env, still_pursuer):
    env = make_env(n_pursuers=0)
    inner = env.unwrapped
    env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [still_pursuer(20.0, 0.0)]})
    assert len(inner.sensed.pursuer_positions) == 0  # 20 m > R_e = 15: not sensed, no force
    env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [still_pursuer(10.0, 0.0)]})
    assert len(inner.sensed.pursuer_positions) == 1
    assert PotentialField().action(inner.sensed)[0] < 0  # pushed away, west


def test_the_default_scaffold_of_conf_is_the_potential_fields_own_defaults():
    from dataclasses import fields

    from cep.runs.config import TrainRun
    from cep.runs.groups import default_planner

    own = {f.name: f.default for f in fields(PotentialField) if f.name != "name"}
    assert default_planner() == {"_target_": "cep.agents.planner.PotentialField", **own} and own["k_b"] == 10.0
    assert TrainRun().check().build_planner() == PotentialField()
