"""The episodes behind results/paper/, bit for bit: the digest of every position, velocity and observation of paired
episodes (cep.runs.episodes.EpisodeDigest), recorded on this project's machine when the results were made. A change
that moves any of them changes what the reproduction measures: re-run it, or keep the old path as the default.

numba compiles for the host CPU, so another CPU may round differently and fail here without any change to cep."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cep.agents.planner import PotentialField
from cep.agents.policies import PlannerPolicy, trained_policy
from cep.runs.config import TrainRun
from cep.runs.episodes import episodes_digest, seed_bank

CELLS = {"default": (1.5, 1.5, 30, None), "v1_r1_50": (1.0, 1.0, 50, None), "v2_r2_10": (2.0, 2.0, 10, None),
         "star_30": (1.5, 1.5, 30, "star")}
PLANNER = {
    "default/channels": "3a70b3d04d08d50a28ac9f35c4f252f68b6706b054fdfd21f28699a43b010a61",
    "default/state": "4bfb156d2f377220480eb9825cdc2eac3cc02fbab0e8d74aaf6e6b00a0b88cd6",
    "v1_r1_50/channels": "e810786109ea9e78ecd0c42b47f1d1462a84619dd20289e4329daa9b4a290c16",
    "v1_r1_50/state": "9da534f433367f610f13d4e4cce61a630af04a102017cca805a68f22f75c7777",
    "v2_r2_10/channels": "dd2876c8f1745021356453bb5b7899da891a5ee4a71c78b82f7d63b36f34028a",
    "v2_r2_10/state": "55ed5bc0525421eeed33ecf51666e60ba7381a74b4b241320260ea6320edd5b7",
    "star_30/channels": "48562eed041f0feef44e1758208307bfa0ae7cd08b6ddf6e50aae438a4175105",
    "star_30/state": "371282f22691f9569534b7087c2ca068e63e865a0547d9161aecc89a4e643e57",
}
RANDOM = {
    "default": "2f6268d736fb4499159da2523760bcbdf7cfbb0da94f85ee63ce225cc66fe89c",
    "v1_r1_50": "49099f816d0dc9c41b98ea7954454106c5ab3e07cfa67339f4f992dce13b27f9",
    "v2_r2_10": "277b717a6de6f81ea8d669cdf82ba3424975246b2707b1ae50f8c84a497c6ebb",
    "star_30": "0f1b7c776f0bec7fc0e7fa58385d5548cf3979ab1b5c024ca6ec0c201146b323",
}
#: PFM against the other pursuit strategies (results/pursuers/), recorded before their arithmetic was compiled
PURSUIT = {
    "intercept/v1_r1_50": "c2f92707b37ebcbea0e6df95981723e6fb9789de1a9786353fd10f2ad907cc29",
    "intercept/star_30": "7abc73871645cb6c07990eb70135ddef0d179da2e932a97345f62f5297c10253",
    "guard/v1_r1_50": "363ca2771302503dff44c61a11a8f8492dab1a367d69856a13243991bb9d2d52",
    "guard/star_30": "fdea6585aaf01f91bc1428cd5916c3fe8caaf4b96f9063b563ce506c740804d6",
    "converge/v1_r1_50": "3cbd2d5e3657e42046c1a5a8b2fcc3d4d6fb891f95f297bfc9b070e4bca10658",
    "converge/star_30": "372c79fc0b7f4573c3528d12f73c983847bb78d2ae4fb864c5f8700de7e3425d",
}
#: an untrained model of seed 3 ([16, 16] nets): SR2L deployed and its actor alone (IAC's actor starts the same)
UNTRAINED = {
    "default/deployed": "0a58425ef1e97556d37ac9fb12b1af8ffcb5718438d14384f17e5c6bae83671c",
    "default/actor": "deeeff9a5b6e8d7b1f811066d1909aab500b007c49a3f2d4678469c81c10766e",
    "v1_r1_50/deployed": "f68f70f3c6e85e29bd4392e5fa6ea41db50d79510f086891789a94c5b988bb64",
    "v1_r1_50/actor": "06405ab65c3c47fb301b98b53df64c75e5bd3ce99c99266f4f291975c897c085",
}


def cell_kwargs(name: str, **env) -> dict:
    v, r, m, arena = CELLS[name]
    kwargs = replace(TrainRun(), speed_ratio=v, sensing_ratio=r, pursuers=m).env_kwargs()
    return {**kwargs, **({"arena": arena} if arena else {}), **env}


class RandomActions:
    label = "random"

    def __init__(self, seed):
        self.rng = np.random.default_rng(seed)

    def act(self, obs, envs):
        return self.rng.uniform(-1, 1, (len(envs), 2)).astype(np.float32), None


@pytest.mark.parametrize("key", PLANNER)
def test_the_planners_episodes_are_those_of_the_results(key):
    name, observation = key.split("/")
    kwargs = cell_kwargs(name, observation=observation)
    assert episodes_digest(kwargs, PlannerPolicy(PotentialField()), seed_bank(1_000_000, 40), 8) == PLANNER[key]


@pytest.mark.parametrize("name", RANDOM)
def test_episodes_of_given_actions_are_those_of_the_results(name):
    assert episodes_digest(cell_kwargs(name), RandomActions(0), seed_bank(1_000_000, 20), 1) == RANDOM[name]


@pytest.mark.parametrize("key", PURSUIT)
def test_the_episodes_against_every_pursuit_strategy_are_those_of_the_results(key):
    strategy, name = key.split("/")
    digest = episodes_digest(cell_kwargs(name, pursuit=strategy), PlannerPolicy(PotentialField()),
                             seed_bank(1_000_000, 24), 8)
    assert digest == PURSUIT[key]


@pytest.fixture(scope="module")
def untrained():
    import torch

    from cep.runs.train import build_model, make_vec_env

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    models = {}
    for agent in ("sr2l", "iac"):
        cfg = TrainRun(seed=3)
        cfg.agent.name = agent
        cfg.agent.sac = replace(cfg.agent.sac, net_arch=[16, 16], buffer_size=1000)
        models[agent] = build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()))
    yield models
    torch.set_num_threads(threads)


@pytest.mark.parametrize("key", UNTRAINED)
def test_sr2l_deployed_and_an_actor_alone_play_the_episodes_of_the_results(key, untrained):
    name, mode = key.split("/")
    seeds = seed_bank(1_000_000, 24)
    assert episodes_digest(cell_kwargs(name), trained_policy(untrained["sr2l"], mode), seeds, 8) == UNTRAINED[key]
    if mode == "actor":
        assert episodes_digest(cell_kwargs(name), trained_policy(untrained["iac"]), seeds, 8) == UNTRAINED[key]


def test_the_digest_sees_a_change_of_one_start_state():
    kwargs = cell_kwargs("default")
    digest = episodes_digest(kwargs, PlannerPolicy(PotentialField()), [5, 6])
    assert digest == episodes_digest(kwargs, PlannerPolicy(PotentialField()), [5, 6], batch=1)
    assert digest != episodes_digest(kwargs, PlannerPolicy(PotentialField()), [5, 7])
    assert digest != episodes_digest(kwargs, PlannerPolicy(PotentialField(k_b=9.0)), [5, 6])


#: 200 env steps of training from the smoke config: SR2L with every buffer and draw it can have, IAC, Algorithm 1 as
#: written; the digests of the networks and of the replay buffer after them
TRAINED = {
    ("agent.scaffold.counterfactuals=2", "agent.scaffold.imitate_on=every_step", "train.cells=table1"): (
        "c484a042b86a38fa860bcf0e42ac19e991442cad4b9346afe182ee29e3ba1065",
        "539de77e86eb00c7999d2a09245c213157bc02080cb772e5d4e8b524f844be04"),
    ("agent=iac",): ("9d03bdf62b2d276524d441060e514d402fa7cc1014909592f0556a1fdabb32c6",
                     "6de15d5be42d6b3420aea510b3bffbcf46c873f4982c794bca950b6e766f2373"),
    ("experiment=paper/algorithm1",): ("8ebefafb1767a61c3c3500daef610a66deb5b0c8d8cc08e7bdfe5ce8e4eec9b9",
                                       "311d9a08acbfba254a81d3d3da1185a62e3a623861b1086fbba8ce710f0acecc"),
}


@pytest.mark.parametrize("overrides", TRAINED, ids=["sr2l_full", "iac", "algorithm1"])
def test_training_learns_what_it_learned_for_the_results(overrides, smoke, untrained):
    from cep.runs.checkpoints import fingerprint
    from cep.runs.train import build_model, make_vec_env

    cfg = smoke(*overrides)
    model = build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()))
    model.learn(total_timesteps=200)
    prints = fingerprint(model)
    assert (prints["policy"], prints["replay_buffer"]) == TRAINED[overrides]


MODELS = Path(__file__).resolve().parents[1] / "results" / "paper" / "models"
#: the default trainings themselves (``python -m cep.train`` and ``agent=iac``, [256, 256] nets, seed 0) to 25
#: episodes (about 2,100 env steps): the digest of every episode record but its wall time (steps, rewards, outcomes)
#: and of the final model's networks. results/paper's SR2L and IAC rows are those trainings run on to their budgets.
DEFAULT_TRAINING = {
    "sr2l": ("3955b86798e0c9768fe2775bc8455a7d1f48cf0e9ddfd7236b152c067a08de14",
             "2a6001d6a12d82d8533ccf7bdc35c750e6dd4c6169cf581f087728031bbe57d9"),
    "iac": ("2ac16f190a31804fc70b61449f3aa72e877b256461fbe6c539e8b83cba9b850f",
            "4dcba88f194e5d2efb9613e8bd368e7110a603ac08872ff0be535a30cea34e4a"),
}


@pytest.mark.slow
@pytest.mark.parametrize("agent", DEFAULT_TRAINING)
def test_the_default_training_learns_what_it_learned_for_the_results(agent, compose, tmp_path):
    import hashlib

    import torch

    from cep.runs.checkpoints import fingerprint
    from cep.runs.records import read_rows
    from cep.runs.train import model_class, train

    cfg = compose(f"agent={agent}", "seed=0", "train.episodes=25", "eval.episodes=1", "train.progress_bar=false")
    threads = torch.get_num_threads()
    try:
        metrics = train(cfg, tmp_path)
        model = model_class(cfg).load(tmp_path / "model.zip", device="cpu")
    finally:
        torch.set_num_threads(threads)
    rows = [{k: v for k, v in row.items() if k != "wall_s"} for row in read_rows(tmp_path / "episodes.csv")]
    assert len(rows) == 25 and metrics["train"]["num_timesteps"] >= 2000
    # the first 25 episodes of the training behind results/paper, committed with its model
    committed = MODELS / ("sr2l_seed0" if agent == "sr2l" else "iac_1000_seed0") / "episodes.csv"
    assert rows == [{k: v for k, v in row.items() if k != "wall_s"} for row in read_rows(committed)][:25]
    records = hashlib.sha256(repr(rows).encode()).hexdigest()
    assert (records, fingerprint(model)["policy"]) == DEFAULT_TRAINING[agent]
