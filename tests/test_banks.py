"""The seed banks by name, and the rule that a run never trains, chooses or fits on the episodes it is judged on."""

import pytest

from cep.runs.banks import (BANK_SIZE, NAMED, TRAINING_STRIDE, Bank, bank_name, named_bank, require_apart,
                            training_bank, training_start)
from cep.runs.config import ConfigError
from cep.sim.checks import ParameterError


def test_the_named_banks_are_disjoint_and_below_every_training_seed():
    firsts = sorted(NAMED.values())
    assert firsts == [1_000_000, 2_000_000, 4_000_000, 7_000_000]
    assert all(b - a >= BANK_SIZE for a, b in zip(firsts, firsts[1:]))
    assert firsts[-1] + BANK_SIZE <= TRAINING_STRIDE == training_start(0, 0)
    assert bank_name(7_000_000) == "test" and bank_name(1_000_000) == "tuning" and bank_name(5) == "custom"


def test_one_training_seed_never_reaches_the_next_ones_episodes():
    longest = training_bank(0, 10**7 + 64)  # the most episodes and envs a run may have
    assert not longest.overlaps(training_bank(1, 1)) and longest.stop <= training_start(1, 0)


def test_the_values_that_keep_a_bank_clear_are_computed_exactly():
    judged = Bank("evaluation bank", "eval.seed", 1_000_000, 1000)
    validation = Bank("validations", "train.select_seed", 999_990, 20)
    assert validation.overlaps(judged)
    assert validation.allowed_values(judged) == "<= 999980 or >= 1001000"  # 999,980 + 20 ends at 1,000,000
    assert not Bank("v", "k", 999_980, 20).overlaps(judged) and not Bank("v", "k", 1_001_000, 20).overlaps(judged)
    assert Bank("v", "k", 1_000_980, 20).overlaps(judged)
    # a training seed s plays (s + 1) * 2^24 + k: a bank placed at 2^24 is met only by seed 0
    moved = Bank("evaluation bank", "eval.seed", TRAINING_STRIDE, 1000)
    assert training_bank(0, 100).allowed_values(moved) == ">= 1"
    assert training_bank(5, 100).allowed_values(Bank("b", "k", 6 * TRAINING_STRIDE + 50, 10)) == "<= 4 or >= 6"
    with pytest.raises(ParameterError, match=r"seed=0: the training episodes \(reset seeds \(seed \+ 1\) \* 16777216 "
                                             r"\+ k, k < 100: \[16777216, 16777316\)\) overlaps"):
        require_apart(training_bank(0, 100), moved, "why")
    assert Bank("empty", "k", 1_000_000, 0).overlaps(judged) is False


def test_eval_bank_names_the_seeds_played(compose):
    assert compose("eval.bank=test", entry="evaluate").eval.first_seed == named_bank("test") == 7_000_000
    assert compose(entry="evaluate").eval.first_seed == 1_000_000
    assert compose("eval.seed=123", entry="evaluate").eval.first_seed == 123
    with pytest.raises(ConfigError, match=r"eval.seed=5: a bank of one's own replaces eval.bank=test"):
        compose("eval.bank=test", "eval.seed=5", entry="evaluate")
    with pytest.raises(ConfigError, match=r"eval.bank='holdout': must be one of tuning, test"):
        compose("eval.bank=holdout", entry="evaluate")


@pytest.mark.parametrize("overrides, message", [
    # the evaluation moved onto seed 0's training episodes: the moved key is named
    (("eval.seed=16777216",), r"eval.seed=16777216: the evaluation bank .* overlaps the training episodes .*"
                              r"eval.seed must be <= 16776216 or >= 16777220"),
    # both moved: the training seed is named
    (("seed=1", "eval.seed=33554432"), r"seed=1: the training episodes .* must be <= 0 or >= 2"),
    (("train.select_every=5", "train.select_seed=7000010"),
     r"train.select_seed=7000010: the validations .* overlaps the test bank .*train.select_seed must be <= 6999980 "
     r"or >= 8000000"),
    (("train.distil_rounds=1", "train.distil_seed=6999800"), r"train.distil_seed=6999800: .* overlaps the test bank"),
])
def test_a_run_that_would_learn_from_a_bank_it_is_judged_on_is_refused_by_name(smoke, overrides, message):
    with pytest.raises(ConfigError, match=message):
        smoke(*overrides)


def test_a_run_may_be_evaluated_on_the_test_bank_and_the_banks_beside_it_are_fine(smoke):
    assert smoke("eval.bank=test", "train.eval_every=1").eval.first_seed == 7_000_000
    assert smoke("train.select_every=5", "train.select_seed=6999980").train.select_seed == 6_999_980
    assert smoke("eval.seed=16777216", "seed=1").eval.first_seed == 16_777_216  # seed 1 starts at 2 * 2^24


@pytest.mark.parametrize("overrides, message", [
    # a bank of one's own that starts inside the test bank, or runs into it
    (("agent=planner", "eval.seed=7000001"), r"eval.seed=7000001: the seed bank of one's own .* overlaps the test "
                                             r"bank .*eval.seed must be <= 6999800 or >= 8000000"),
    (("agent=planner", "eval.seed=6999990", "eval.episodes=20"), r"eval.seed=6999990: .* overlaps the test bank"),
    # a named bank holds BANK_SIZE episodes: more would play the next bank's start states
    (("agent=planner", "eval.episodes=1000001"), r"eval.episodes=1000001: the tuning bank holds 1000000 episodes"),
    (("agent=planner", "eval.bank=test", "eval.episodes=1000001"), r"eval.episodes=1000001: the test bank holds"),
])
def test_an_evaluation_never_reaches_the_test_bank_by_a_seed_of_its_own(compose, overrides, message):
    with pytest.raises(ConfigError, match=message):
        compose(*overrides, entry="evaluate")
    assert compose("agent=planner", "eval.seed=6999800", entry="evaluate").eval.first_seed == 6_999_800
    assert compose("agent=planner", "eval.episodes=1000000", entry="evaluate").eval.episodes == 1_000_000


@pytest.mark.parametrize("overrides, message", [
    # the validations on the distillation's episodes: the moved key is named
    (("train.select_every=5", "train.select_seed=4000000", "train.distil_rounds=1"),
     r"train.select_seed=4000000: the validations .* overlaps the distillation's episodes .*train.select_seed must "
     r"be <= 3999980 or >= 4000500"),
    (("train.select_every=5", "train.distil_rounds=1", "train.distil_seed=1999990"),
     r"train.distil_seed=1999990: the distillation's episodes .* overlaps the validations"),
    # the distillation on seed 0's training episodes
    (("train.distil_rounds=1", "train.distil_seed=16777200"),
     r"train.distil_seed=16777200: the distillation's episodes .* overlaps the training episodes"),
])
def test_the_banks_that_shape_a_model_are_kept_apart_from_each_other(smoke, overrides, message):
    with pytest.raises(ConfigError, match=message):
        smoke(*overrides)
