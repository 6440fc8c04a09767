"""The seed banks: which reset seeds each part of a run plays, by name, and the rule that keeps them apart.

Episode k of a bank starts from ``reset(seed=first + k)``, so every policy played on a bank meets the same start
states (paired comparisons). The banks, each with room for :data:`BANK_SIZE` episodes:

| bank | first seed | played by |
| --- | --- | --- |
| ``tuning`` | 1,000,000 | every development choice: evaluations, screens, probes (``eval.bank=tuning``, the default) |
| ``selection`` | 2,000,000 | the model selection's validations (``train.select_seed``) |
| ``distillation`` | 4,000,000 | the DAgger rounds after training (``train.distil_seed``) |
| ``test`` | 7,000,000 | the final reports only (``eval.bank=test``); nothing is chosen on it |
| training | (s + 1) * 2^24 | episode k of a run with ``seed`` s starts from ``reset(seed=(s + 1) * 2^24 + k)`` |

A training run refuses, by the key that placed it, any bank that would meet another it must stay apart from: its
training episodes, the validations and the distillation never meet the evaluation's bank or the test bank (an
actor fitted or chosen on the episodes it is judged on would be judged on its own training data). The shipped
banks lie below 2^24, where no training seed reaches; the rule guards a bank moved by hand.
"""

from __future__ import annotations

from dataclasses import dataclass

from cep.sim.checks import ParameterError

#: the episodes each named bank has room for before the next one's first seed
BANK_SIZE = 1_000_000
NAMED = {"tuning": 1_000_000, "selection": 2_000_000, "distillation": 4_000_000, "test": 7_000_000}
#: the banks ``eval.bank`` may name: development evaluations, and the held-out reports
EVALUATION_BANKS = ("tuning", "test")
#: training seed s plays the reset seeds (s + 1) * TRAINING_STRIDE + k: beyond every shipped bank, and one seed's
#: episodes never reach the next seed's (at most 1e7 episodes and 64 envs a run)
TRAINING_STRIDE = 2**24
#: an evaluation bank is kept clear of training for at least a Table 1 cell's episodes
JUDGED_EPISODES = 1000


@dataclass(frozen=True)
class Bank:
    """A range of reset seeds ``first + k``, ``k < episodes``, placed by config ``key`` (whose value is ``value``)
    as ``first = scale * value + offset``."""

    name: str
    key: str
    value: int
    episodes: int
    scale: int = 1
    offset: int = 0

    @property
    def first(self) -> int:
        return self.scale * self.value + self.offset

    @property
    def stop(self) -> int:
        return self.first + self.episodes

    def overlaps(self, other: "Bank") -> bool:
        return bool(self.episodes and other.episodes) and self.first < other.stop and other.first < self.stop

    def describe(self) -> str:
        place = f"{self.key} + k" if (self.scale, self.offset) == (1, 0) else \
            f"({self.key} + 1) * {self.scale} + k" if self.scale == self.offset else f"{self.first} + k"
        return f"the {self.name} (reset seeds {place}, k < {self.episodes}: [{self.first}, {self.stop}))"

    def allowed_values(self, other: "Bank") -> str:
        """The values of ``key`` that keep this bank clear of ``other``, in words."""
        low = (other.first - self.offset - self.episodes) // self.scale  # the largest value that ends before other
        high = -(-(other.stop - self.offset) // self.scale)  # the smallest value that starts after it
        below = f"<= {low}" if low >= 0 else ""
        return " or ".join(x for x in (below, f">= {high}") if x)


def named_bank(name: str) -> int:
    """The first seed of a named bank."""
    return NAMED[name]


def bank_name(first: int) -> str:
    """The name of the bank starting at ``first`` (``custom`` when it is none of the named ones)."""
    return next((name for name, seed in NAMED.items() if seed == first), "custom")


def training_bank(seed: int, episodes: int) -> Bank:
    """The start states of a training run's ``episodes`` resets (its budget, plus the one each env starts after the
    last)."""
    return Bank("training episodes", "seed", seed, episodes, TRAINING_STRIDE, TRAINING_STRIDE)


def training_start(seed: int, episode: int) -> int:
    """The reset seed of training episode ``episode`` (from 0) of a run with ``seed``."""
    return training_bank(seed, 0).first + episode


def require_apart(bank: Bank, other: Bank, why: str) -> None:
    """ParameterError named by ``bank.key`` when the two banks meet, with the values of the key that would not."""
    if bank.overlaps(other):
        raise ParameterError(bank.key, bank.value, f"{bank.describe()} overlaps {other.describe()}: {why}; "
                             f"{bank.key} must be {bank.allowed_values(other)}")
