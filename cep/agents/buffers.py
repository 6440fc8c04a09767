"""Replay buffers whose draws belong to the run: SB3's buffers sample with NumPy's global generator
(``np.random.randint``), so anything else that draws from it, or seeds it, would change what a run learns. These
sample with a generator of their own, seeded by the run and pickled with the buffer (so a checkpoint carries it).
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np
from stable_baselines3.common.buffers import NStepReplayBuffer, ReplayBuffer


@contextmanager
def numpy_global_state(state: np.random.RandomState):
    """Run the block with NumPy's global (legacy) generator in ``state``'s state, then put both back: ``state``
    has advanced by the block's draws, the global generator is as before."""
    outer = np.random.get_state()
    np.random.set_state(state.get_state())
    try:
        yield
    finally:
        state.set_state(np.random.get_state())
        np.random.set_state(outer)


class SeededSampling:
    """Mixin for an SB3 replay buffer: its ``sample`` draws from the buffer's own ``sampling_state`` (a
    ``RandomState`` seeded with ``seed``; SB3's code draws through ``np.random``, so the state is swapped in for the
    call, :func:`numpy_global_state`)."""

    def __init__(self, *args, seed=None, **kwargs):
        super().__init__(*args, **kwargs)
        self.sampling_state = np.random.RandomState(seed)

    def sample(self, batch_size: int, env=None):
        with numpy_global_state(self.sampling_state):
            return super().sample(batch_size, env)


class SeededReplayBuffer(SeededSampling, ReplayBuffer):
    """SB3's one-step replay buffer, sampling with its own generator."""


class SeededNStepReplayBuffer(SeededSampling, NStepReplayBuffer):
    """SB3's n-step replay buffer, sampling with its own generator."""


#: the stream of the run's seed that seeds its replay buffer's draws
BUFFER_STREAM = 4


def buffer_seed(seed: int | None, stream: int = BUFFER_STREAM) -> list[int] | None:
    """The seed of a buffer's generator: the run's seed and a stream of its own (None: unseeded)."""
    return None if seed is None else [int(seed), stream]


def seeded_buffer(n_steps: int, gamma: float, seed: int | None) -> tuple[type, dict]:
    """(replay_buffer_class, replay_buffer_kwargs) of SB3's SAC for a run's buffer: one-step or n-step, seeded."""
    if n_steps > 1:
        return SeededNStepReplayBuffer, {"n_steps": n_steps, "gamma": gamma, "seed": buffer_seed(seed)}
    return SeededReplayBuffer, {"seed": buffer_seed(seed)}
