"""The deployed policy copied into the actor after training (train.distil_rounds): the labeller's DAgger roles, a fit
that moves only the actor's mean towards the teacher, same-seed equality, the run folder's two models, refusals."""

import shutil
import gymnasium as gym
import numpy as np
import pytest
import torch

import cep
from cep.agents.policies import DeployedSR2L, deterministic_actions, load_policy
from cep.agents.sr2l import SR2L
from cep.runs.config import ConfigError
from cep.runs.distil import Labeller, action_loss, distil_deployed, state_weights
from cep.runs.records import sha256_file
from cep.runs.train import BEFORE_DISTIL, build_model, make_vec_env, train

DISTIL = ("train.distil_rounds=2", "train.distil_episodes=3", "train.distil_epochs=20", "train.distil_lr=1e-3")


def _model(cfg, seed, folder):
    """An untrained SR2L model of ``cfg`` (its own init seed), saved to and loaded from ``folder``."""
    model = build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()))
    model.set_random_seed(seed)
    model.policy.actor.mu.reset_parameters()  # another actor than the default init of seed 0
    model.save(folder / f"model{seed}.zip")
    return SR2L.load(folder / f"model{seed}.zip", device="cpu")


def _state(module):
    return {k: v.clone() for k, v in module.state_dict().items()}


def _same(a, b):
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_the_labeller_plays_the_teacher_or_the_student_and_labels_with_the_teacher(smoke, tmp_path):
    cfg = smoke("pursuers=10")
    teacher, student = _model(cfg, 1, tmp_path), _model(cfg, 2, tmp_path)
    envs = [gym.make(cep.ENV_ID, **cfg.env_kwargs()) for _ in range(3)]
    obs = np.stack([env.reset(seed=10 + i)[0] for i, env in enumerate(envs)])
    sims = [env.unwrapped for env in envs]
    deployed, _ = DeployedSR2L(teacher).act(obs, sims)
    for play_teacher in (True, False):
        labeller = Labeller(DeployedSR2L(teacher), student, play_teacher)
        played, _ = labeller.act(obs, sims)
        expected = deployed if play_teacher else deterministic_actions(student, obs)
        np.testing.assert_array_equal(played, expected)
        np.testing.assert_array_equal(labeller.labels[0], deployed)
        np.testing.assert_array_equal(labeller.observations[0], obs)
    assert not np.array_equal(deterministic_actions(student, obs), deployed)  # the two roles differ here


def test_the_fit_moves_only_the_actors_mean_towards_the_teacher_and_repeats_per_seed(smoke, tmp_path):
    cfg = smoke("pursuers=10", *DISTIL)
    teacher = _model(cfg, 1, tmp_path)
    teacher_before = _state(teacher.policy)
    students = [_model(cfg, 2, tmp_path) for _ in range(2)]
    untouched = _state(students[0].critic), students[0].policy.actor.log_std.state_dict()
    mean_before = _state(students[0].policy.actor.mu)
    infos = [distil_deployed(student, teacher, cfg) for student in students]
    first = infos[0]["per_round"]
    assert infos[0]["rounds"] == 2 and len(first) == 2 and first[0]["states"] < first[1]["states"]
    assert infos[0]["states"] == first[1]["states"] and infos[0]["mse"] == first[1]["mse"]
    assert all(r["mse"] < r["mse_before"] for r in first)  # each round's fit brings the actor nearer its labels
    assert _same(_state(students[0].policy), _state(students[1].policy))  # same seed, same actor, bit for bit
    assert [r for i in infos for r in i["per_round"]] == first * 2
    assert _same(_state(students[0].critic), untouched[0])
    assert _same(students[0].policy.actor.log_std.state_dict(), untouched[1])
    assert not _same(_state(students[0].policy.actor.mu), mean_before)
    assert _same(_state(teacher.policy), teacher_before)  # the teacher stays as trained


def test_a_distilled_run_keeps_the_trained_model_beside_the_distilled_one(root, smoke, tmp_path):
    plain = train(smoke("train.episodes=2"), tmp_path / "plain")
    distilled = train(smoke("train.episodes=2", *DISTIL), tmp_path / "distilled")
    assert "distil" not in plain["train"]
    info = distilled["train"]["distil"]
    assert info["rounds"] == 2 and info["states"] > 0 and info["wall_s"] >= 0
    assert plain["train"]["num_timesteps"] == distilled["train"]["num_timesteps"]

    def actor(path):
        return load_policy(path, "actor").model.policy.actor.state_dict()
    assert _same(actor(tmp_path / "plain" / "model.zip"), actor(tmp_path / "distilled" / BEFORE_DISTIL))
    assert not _same(actor(tmp_path / "distilled" / "model.zip"), actor(tmp_path / "distilled" / BEFORE_DISTIL))
    assert distilled["policy"] == plain["policy"] == "sr2l"  # the final evaluation: the distilled run deployed
    # scripts/distil.py on the plain run makes the same actor as the distillation at the end of training
    _script(root).distil_run(tmp_path / "plain", tmp_path / "afterwards", list(DISTIL))
    assert _same(actor(tmp_path / "afterwards" / "model.zip"), actor(tmp_path / "distilled" / "model.zip"))


def test_the_direction_loss_keeps_the_speed_that_the_squared_error_averages_away():
    # two labels at full speed, east and north: the squared error's best single action is their mean (0.5, 0.5),
    # at 0.71 of full speed; the direction loss prefers the unit vector between them
    labels = torch.tensor([[1.0, 0.0], [0.0, 1.0]])
    mean, unit = torch.tensor([[0.5, 0.5]] * 2), torch.tensor([[2 ** -0.5, 2 ** -0.5]] * 2)
    assert action_loss(mean, labels, "mse").tolist() == [0.5, 0.5]
    assert action_loss(unit, labels, "mse").mean().item() == pytest.approx(2 - 2 ** 0.5)  # 0.586: worse
    assert action_loss(unit, labels, "direction").mean().item() == pytest.approx(2 - 2 ** 0.5)  # directions only
    assert action_loss(mean, labels, "direction").mean().item() == pytest.approx(2 - 2 ** 0.5 + (1 - 2 ** -0.5) ** 2)
    # the speed is compared clipped to 1, as the env clips the command: (1, 1) reads as full speed north-east
    assert action_loss(torch.tensor([[1.0, 1.0]]), torch.tensor([[2 ** -0.5, 2 ** -0.5]]), "direction").item() \
        == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("overrides, message", [
    (("train.distil_rounds=-1",), r"train.distil_rounds=-1: must be an integer in \[0, 100\]"),
    (("train.distil_rounds=101",), r"train.distil_rounds=101"),
    (("train.distil_episodes=0",), r"train.distil_episodes=0"),
    (("train.distil_epochs=0",), r"train.distil_epochs=0"),
    (("train.distil_lr=0",), r"train.distil_lr=0.0: must be a finite number in \(0, 1\]"),
    (("train.distil_lr=2",), r"train.distil_lr=2"),
    (("train.distil_loss=l1",), r"train.distil_loss='l1': must be one of mse, direction"),
    (("agent=iac", "train.distil_rounds=1"), r"train.distil_rounds=1: must be 0 for agent=iac"),
    (("train.distil_rounds=1", "train.distil_seed=999800"),  # 999,800 + 500 episodes reach the eval bank's 1,000,000
     r"train.distil_seed=999800: the distillation's episodes \(reset seeds train.distil_seed \+ k, k < 500: "
     r"\[999800, 1000300\)\) overlaps the evaluation bank .*train.distil_seed must be <= 999500 or >= 1001000"),
    (("train.distil_teacher=nope",),
     r"train.distil_teacher='nope': must be one of noisy, oracle, oracle_20, oracle_anchored, oracle_anchored_40, pfm"),
    (("train.distil_teacher=3",), r"train.distil_teacher=3: must be deployed, a conf/planner/ option or a mapping"),
    (("train.distil_rounds=2", "train.distil_episodes=10", "train.distil_seed=4294967280"),
     r"train.distil_seed=4294967280: must be an integer in \[0, 4294967276\]"),
])
def test_bad_distillation_values_are_refused_by_name(smoke, overrides, message):
    # seeds just below the evaluation bank are fine: 999,500 + 500 episodes end at 999,999
    assert smoke("train.distil_rounds=1", "train.distil_seed=999500").train.distil_seed == 999_500
    with pytest.raises(ConfigError, match=message):
        smoke(*overrides)


def _script(root):
    import importlib.util

    spec = importlib.util.spec_from_file_location("distil_script", root / "scripts" / "distil.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_script_distils_a_finished_run_into_a_new_folder(root, smoke, run_folder, tmp_path):
    from cep.runs.run_files import load_run_config

    script = _script(root)
    run = run_folder(smoke("pursuers=10"), tmp_path / "run")
    script.distil_run(run, tmp_path / "out", ["train.distil_rounds=2", "train.distil_episodes=3"])
    cfg = load_run_config(tmp_path / "out")
    assert (cfg.train.distil_rounds, cfg.train.distil_episodes, cfg.train.distil_epochs) == (2, 3, 10)
    assert (tmp_path / "out" / BEFORE_DISTIL).read_bytes() == (run / "model.zip").read_bytes()
    teacher, student = (SR2L.load(run / "model.zip", device="cpu") for _ in range(2))
    info = distil_deployed(student, teacher, cfg)  # in-process, the same config: the same actor
    saved = SR2L.load(tmp_path / "out" / "model.zip", device="cpu")
    assert _same(_state(saved.policy), _state(student.policy))
    assert (tmp_path / "out" / "distil.json").read_text().count(str(info["states"])) >= 1
    with pytest.raises(ConfigError, match="out=.*exists already"):
        script.distil_run(run, tmp_path / "out", [])
    with pytest.raises(ConfigError, match="overrides='train.episodes=3': must be KEY=VALUE"):
        script.distil_run(run, tmp_path / "other", ["train.episodes=3"])
    with pytest.raises(ConfigError, match="train.distil_lr='x': Value 'x' of type 'str' could not be converted"):
        script.distil_run(run, tmp_path / "other", ["train.distil_lr=x"])
    with pytest.raises(SystemExit, match="cep: pursuit='nope': must be one of"):
        script.main([str(run), str(tmp_path / "other"), "pursuit=nope"])
    iac = run_folder(smoke("agent=iac"), tmp_path / "iac")
    with pytest.raises(ConfigError, match="train.distil_rounds=4: must be 0 for agent=iac"):
        script.distil_run(iac, tmp_path / "other", [])
    assert not (tmp_path / "other").exists()  # nothing written for a refused call


def test_a_planner_teaches_the_distillation_with_its_own_actions(smoke, tmp_path):
    from cep.agents.planner import PotentialField

    cfg = smoke("pursuers=10", *DISTIL, "train.distil_teacher=pfm")
    assert cfg.train.teacher_planner() == PotentialField()
    student = _model(cfg, 2, tmp_path)
    info = distil_deployed(student, _model(cfg, 1, tmp_path), cfg, progress=tmp_path / "rounds")
    with np.load(tmp_path / "rounds" / "round_0" / "labels.npz") as saved:  # round 0: PFM plays and labels
        obs, labels = saved["observations"], saved["labels"]
    assert info["rounds"] == 2 and len(obs) == len(labels) > 0
    envs = [gym.make(cep.ENV_ID, **cfg.env_kwargs())]
    envs[0].reset(seed=cfg.train.distil_seed)
    first = PotentialField().action(envs[0].unwrapped.sensed)  # the first label is PFM's action at the first state
    np.testing.assert_array_equal(labels[0], first)


def test_the_anchored_oracle_teaches_the_frozen_actors_own_actions_but_where_it_corrects_them(smoke, tmp_path):
    cfg = smoke("pursuers=10", *DISTIL, "train.distil_teacher=oracle_anchored")
    teacher = _model(cfg, 1, tmp_path)
    info = distil_deployed(_model(cfg, 2, tmp_path), teacher, cfg, progress=tmp_path / "rounds")
    with np.load(tmp_path / "rounds" / "round_0" / "labels.npz") as saved:
        obs, labels = saved["observations"], saved["labels"]
    own = deterministic_actions(teacher, obs)  # the frozen model's actor, not the student it teaches
    kept = np.all(labels == own, axis=1)
    directions = np.array([(np.cos(a), np.sin(a)) for a in 2 * np.pi * np.arange(8) / 8], dtype=np.float32)
    headings = np.array([np.abs(directions - label).max(axis=1).min() < 1e-6 for label in labels])
    assert info["rounds"] == 2 and len(labels) > 0 and kept.mean() > 0.5 and np.all(kept | headings)
    assert info["corrected_states"] == sum(r["corrected"] for r in info["per_round"]) <= info["states"]
    assert info["per_round"][0]["corrected"] == int((~kept).sum())  # round 0: every label not the actor's own
    assert "corrected_states" not in distil_deployed(_model(cfg, 2, tmp_path), teacher, smoke(
        "pursuers=10", *DISTIL, "train.distil_rounds=1"))
    with np.load(tmp_path / "rounds" / "round_0" / "labels.npz") as saved:  # the flags sealed with the labels
        np.testing.assert_array_equal(saved["corrected"], ~kept)


def test_the_corrected_states_weigh_as_configured_and_a_resumed_weighted_fit_is_the_uninterrupted_one(smoke,
                                                                                                     tmp_path):
    np.testing.assert_array_equal(state_weights([np.array([True, False]), np.array([False, True, True])], 30.0,
                                                "cpu").numpy(), [30, 1, 1, 30, 30])
    assert state_weights([np.array([True])], 1.0, "cpu") is None  # a plain mean: the unweighted fit bit for bit
    weighted = smoke("pursuers=10", *DISTIL, "train.distil_teacher=oracle_anchored",
                     "train.distil_corrected_weight=30")
    teacher = _model(weighted, 1, tmp_path)
    whole = _model(weighted, 2, tmp_path)
    info = distil_deployed(whole, teacher, weighted, progress=tmp_path / "rounds")
    assert info["corrected_states"] > 0  # else the weight changes nothing and the comparison below means nothing
    plain = _model(weighted, 2, tmp_path)
    distil_deployed(plain, teacher, smoke("pursuers=10", *DISTIL, "train.distil_teacher=oracle_anchored"))
    assert not _same(_state(whole.policy.actor), _state(plain.policy.actor))
    shutil.rmtree(tmp_path / "rounds" / "round_1")  # stopped after round 0: its flags come back from its folder
    resumed = _model(weighted, 2, tmp_path)
    assert distil_deployed(resumed, teacher, weighted, progress=tmp_path / "rounds")["per_round"] == info["per_round"]
    assert _same(_state(resumed.policy.actor), _state(whole.policy.actor))
    planned = smoke("pursuers=10", *DISTIL, "train.distil_rounds=1", "train.distil_teacher=pfm")
    distil_deployed(_model(planned, 2, tmp_path), teacher, planned, progress=tmp_path / "pfm")  # a round, no flags
    with pytest.raises(ConfigError, match=r"train.distil_corrected_weight=30.0: .*a round of this distillation holds "
                                          r"no flags"):
        distil_deployed(_model(weighted, 2, tmp_path), teacher, weighted, progress=tmp_path / "pfm")


def test_a_correcting_teacher_that_flags_other_states_than_it_labels_is_refused(smoke, tmp_path):
    class Miscounting:
        corrects_actor = True

        def act(self, obs, envs):
            return np.zeros((len(obs), 2), dtype=np.float32), np.zeros(len(obs) + 1, dtype=bool)

    cfg = smoke("pursuers=10")
    labeller = Labeller(Miscounting(), _model(cfg, 2, tmp_path), play_teacher=True)
    with pytest.raises(ValueError, match=r"flags each of the 3 states it is asked about: its act returned flags of "
                                         r"shape \(4,\)"):
        labeller.act(np.zeros((3, 5), dtype=np.float32), [None] * 3)


@pytest.mark.parametrize("overrides, message", [
    (("train.distil_corrected_weight=0.5",), r"train.distil_corrected_weight=0.5: must be a finite number in "
                                              r"\[1, 1000\]"),
    (("train.distil_teacher=oracle_anchored", "train.distil_corrected_weight=1001"),
     r"train.distil_corrected_weight=1001.0: must be a finite number in \[1, 1000\]"),
    (("train.distil_rounds=1", "train.distil_corrected_weight=30"),
     r"train.distil_corrected_weight=30.0: weighs the states a correcting teacher corrected: it needs "
     r"train.distil_teacher=oracle_anchored or oracle_anchored_40"),
    (("train.distil_teacher=pfm", "train.distil_corrected_weight=30"),
     r"train.distil_corrected_weight=30.0: weighs the states a correcting teacher corrected"),
])
def test_a_weight_of_the_corrected_states_without_a_correcting_teacher_or_out_of_range_is_refused(smoke, overrides,
                                                                                                   message):
    with pytest.raises(ConfigError, match=message):
        smoke(*overrides)


def test_expert_iteration_distils_each_iterations_deployed_policy_and_keeps_the_validated_best(root, smoke,
                                                                                              tmp_path):
    from cep.runs.selection import SELECTION_FILE
    from cep.runs.records import read_rows

    once = train(smoke("train.episodes=2", *DISTIL), tmp_path / "once")
    iterated = train(smoke("train.episodes=2", *DISTIL, "train.distil_iterations=3", "train.select_episodes=2"),
                     tmp_path / "iterated")
    run = tmp_path / "iterated"

    def actor(path):
        return load_policy(path, "actor").model.policy.actor.state_dict()
    # iteration 1 is the distillation once; iteration 2 is scripts/distil.py on iteration 1's model, bit for bit
    assert _same(actor(run / "model_distil_1.zip"), actor(tmp_path / "once" / "model.zip"))
    (tmp_path / "first").mkdir()
    for name in ("config.yaml", "model_distil_1.zip"):
        shutil.copy(run / name, tmp_path / "first" / ("model.zip" if name.endswith(".zip") else name))
    _script(root).distil_run(tmp_path / "first", tmp_path / "second", list(DISTIL))
    assert _same(actor(run / "model_distil_2.zip"), actor(tmp_path / "second" / "model.zip"))
    assert not _same(actor(run / "model_distil_2.zip"), actor(run / "model_distil_1.zip"))
    rows = read_rows(run / "distil_selection" / SELECTION_FILE)
    info = iterated["train"]["distil"]
    assert [r["episode"] for r in rows] == [1, 2, 3] and len(info["iterations"]) == 3
    best = max(rows, key=lambda r: (r["escape_rate"], r["mean_reward_per_step"]))  # the earliest of the best
    assert info["selected_iteration"] == best["episode"]
    assert _same(actor(run / "model.zip"), actor(run / f"model_distil_{best['episode']}.zip"))
    assert once["train"]["num_timesteps"] == iterated["train"]["num_timesteps"]


@pytest.mark.parametrize("overrides, message", [
    (("train.distil_iterations=0",), r"train.distil_iterations=0: must be an integer in \[1, 20\]"),
    (("train.distil_iterations=2", "train.distil_rounds=0"), r"train.distil_iterations=2: iterates a distillation"),
    (("train.distil_iterations=2", "train.distil_rounds=1", "train.distil_teacher=pfm"),
     r"train.distil_iterations=2: .*train.distil_teacher=deployed"),
])
def test_bad_iterations_are_refused_by_name(smoke, overrides, message):
    with pytest.raises(ConfigError, match=message):
        smoke(*overrides)


def test_a_distillation_of_another_teacher_is_not_taken_for_done(smoke, tmp_path):
    from cep.runs.train import _distil_once

    cfg = smoke("train.episodes=2", *DISTIL)
    train(cfg, tmp_path / "run")
    run = tmp_path / "run"
    first, again = run / BEFORE_DISTIL, run / "model.zip"  # two different teachers

    def once(teacher, target):
        return _distil_once(SR2L.load(first, device="cpu"), teacher, target, tmp_path / "progress", cfg)
    assert once(first, tmp_path / "a.zip")[2]  # distilled now
    assert not once(first, tmp_path / "a.zip")[2]  # found done
    assert once(again, tmp_path / "a.zip")[2]  # another teacher (a resume that trained further): distilled again
    assert (tmp_path / "progress" / "TEACHER.sha256").read_text() == sha256_file(again)


def test_the_script_distils_an_iterated_run_once_with_any_teacher(root, smoke, run_folder, tmp_path):
    from cep.runs.run_files import load_run_config

    run = run_folder(smoke("train.distil_rounds=1", "train.distil_iterations=3"), tmp_path / "run")
    _script(root).distil_run(run, tmp_path / "out", ["train.distil_episodes=2", "train.distil_teacher=pfm"])
    assert load_run_config(tmp_path / "out").train.distil_iterations == 1
