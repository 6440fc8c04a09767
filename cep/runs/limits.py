"""The limits of a run where there is no natural bound, so that nothing large is allocated or run by mistake, and the
machine's: its memory (what the replay buffer, a batch and the networks need of it) and its devices."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from cep.sim import checks
from cep.sim.checks import ParameterError

#: numpy's legacy seeding (SB3's set_random_seed) takes seeds in [0, 2^32 - 1]; so does every seed of a run
SEED_MAX = 2**32 - 1
#: the replay buffer, a sampled batch and the networks together must fit in this fraction of the machine's memory
MEMORY_FRACTION = 0.5
#: envs stepped in one process (DummyVecEnv): beyond the cores, more envs are only slower
MAX_ENVS = 64
#: episodes run in lockstep by an evaluation (that many envs built at once)
MAX_EVAL_BATCH = 1024
#: every episode's record is held in memory and written to episodes.csv (~300 B each)
MAX_EPISODES = 10_000_000
#: steps before time-out: SB3's step budget train.episodes * t_max * n_envs must stay an int64
MAX_T_MAX = 10_000_000
#: the observation is float32 and only the ratio of the weights matters: K_s, W_l, W_b within [.., 1e6]
MAX_STATE_SCALE, MIN_K_S = 1e6, 1e-6
#: SB3 stores rewards as float32: a bonus or a penalty beyond 1e6 swamps the per-step reward (~1)
MAX_REWARD_TERM = 1e6
#: torch.set_num_threads
MAX_TORCH_THREADS = 256
#: the evader's longest step Ve_max * dt (m): rewards are differences of distances, stored as float32 by SB3;
#: a step of 1e6 m leaves any arena (within 1e5 m of the origin, cep.sim.arena.MAX_EXTENT) at once
MAX_EVADER_STEP = 1e6



def machine_memory() -> int:
    """Bytes of memory this process may use: the machine's, or its cgroup's limit when lower."""
    total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    for limit_file in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(limit_file).read_text().strip()
        except OSError:
            continue
        if text.isdigit():
            total = min(total, int(text))
    return total


def check_device(name: str, device: Any) -> str:
    """``cpu``; ``cuda`` or ``cuda:N`` where torch sees CUDA (and N < its device count); ``mps`` where available."""
    allowed = "must be cpu, cuda, cuda:<N> or mps"
    checks.require(isinstance(device, str), name, device, allowed)
    if device == "cpu":
        return device
    import torch

    cuda = re.fullmatch(r"cuda(?::(\d+))?", device)
    if cuda:
        checks.require(torch.cuda.is_available(), name, device,
                       f"CUDA is not available on this machine (torch {torch.__version__}): use device=cpu")
        count = torch.cuda.device_count()
        checks.require(cuda.group(1) is None or int(cuda.group(1)) < count, name, device,
                       f"this machine has {count} CUDA device(s): cuda:0 to cuda:{count - 1}")
        return device
    if device == "mps":
        checks.require(torch.backends.mps.is_available(), name, device,
                       "MPS is not available on this machine: use device=cpu")
        return device
    raise ParameterError(name, device, allowed)
