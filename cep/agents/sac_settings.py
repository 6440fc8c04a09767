"""SAC's settings (shared by IAC and SR2L) beside SAC, as the Scaffold's are beside SR2L: the values, their checks
(so that SB3's assertions never fire), and the memory a run of them needs."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import List, Sequence

from cep.agents.sr2l import SAC_DEFAULTS
from cep.sim import checks
from cep.sim.checks import ParameterError

#: a hidden layer's width and the number of hidden layers: 8 layers of 4096 (SAC's five nets) hold ~2.7 GB
MAX_NET_WIDTH, MAX_NET_DEPTH = 4096, 8
#: gradient steps per update: 1000 at 64x64 nets take ~1 s of every env step
MAX_GRADIENT_STEPS = 1000
#: env steps between updates: 10^5 steps are ~300 default episodes without learning
MAX_TRAIN_FREQ = 100_000
#: SAC's losses are float32: an entropy coefficient above 1e6 drowns the reward (~1 a step) and can overflow
MAX_ENT_COEF = 1e6
def transition_bytes(obs_size: int) -> int:
    """Bytes of one replay-buffer transition: obs and next obs (float32 each), action (2), reward, done, timeout."""
    return (2 * obs_size + 5) * 4


def net_bytes(obs_size: int, net_arch: Sequence[int]) -> int:
    """Bytes of SAC's networks: actor, two critics and their two targets, with gradients and Adam's two moments."""
    def params(inputs: int, outputs: int) -> int:
        sizes = [inputs, *net_arch, outputs]
        return sum((a + 1) * b for a, b in zip(sizes[:-1], sizes[1:]))

    actor, critic = params(obs_size, 4), params(obs_size + 2, 1)  # the actor: mean and log-std of 2 actions
    return 4 * (4 * actor + 2 * critic * 5)  # trained nets x4 (weights, grads, 2 moments); targets x1


def batch_bytes(obs_size: int, batch_size: int, net_arch: Sequence[int]) -> int:
    """Bytes of one gradient step's batch: the sampled transitions and ~12 layers' activations kept for backward."""
    return batch_size * (transition_bytes(obs_size) + 12 * 4 * sum(net_arch))


def check_net_arch(name: str, arch) -> None:
    """Hidden layer widths of a network: at most :data:`MAX_NET_DEPTH` layers, each in [1, :data:`MAX_NET_WIDTH`]."""
    ok = isinstance(arch, Sequence) and len(arch) <= MAX_NET_DEPTH and all(
        isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= MAX_NET_WIDTH for n in arch)
    checks.require(ok, name, arch, f"hidden layer widths in [1, {MAX_NET_WIDTH}], at most {MAX_NET_DEPTH} layers")


@dataclass
class SACConfig:
    """stable-baselines3 SAC hyperparameters (shared by IAC and SR2L), checked here so SB3's assertions never fire.

    Memory: the replay buffer (buffer_size * (2 * obs_size + 5) * 4 bytes; obs_size: env.n_rays, 2 * env.n_rays + 1
    with env.observation=channels, 3 * env.n_rays + 1 with motion), a batch and the networks must fit in
    half the machine's memory together; checked before anything is allocated.
    """

    learning_rate: float = 3e-4  # in (0, 1]
    # transitions, (2 * obs size + 5) * 4 bytes each: ~118 MB with 72 rays' channels
    buffer_size: int = SAC_DEFAULTS["buffer_size"]
    batch_size: int = 256  # in [1, buffer_size]
    # discount: the paper's convergence section's gamma = 0.001 (the reward is a per-step regret), in [0, 1]
    gamma: float = SAC_DEFAULTS["gamma"]
    tau: float = 0.005  # in (0, 1]
    # env steps of warm-up (uniform random actions; SR2L's scaffold still acts), >= 0
    learning_starts: int = SAC_DEFAULTS["learning_starts"]
    train_freq: int = 1  # env steps between updates, in [1, 1e5]
    gradient_steps: int = 1  # per update, in [1, 1000] (SB3's -1, "as many as steps collected", is not offered)
    ent_coef: str = "auto"  # "auto", "auto_<x>" (learned, starting at x) or a number, x in (0, 1e6]
    # hidden widths in [1, 4096], at most 8 layers; [256, 256] (the paper gives none): the distilled actor needs them
    # (docs/deviations.md)
    net_arch: List[int] = field(default_factory=lambda: [256, 256])
    n_steps: int = 1  # n-step returns of the critic's target (SB3's NStepReplayBuffer), in [1, t_max]; 1: one-step

    def check(self, obs_size: int, buffers: float, *, memory_budget: int, max_n_steps: int) -> None:
        """``obs_size``: the observation's length (``EnvConfig.observation_size``); ``buffers``: replay buffers
        of ``buffer_size`` each (one more with SR2L's counterfactual side buffer, half one more with its memory of
        take-overs to imitate: an observation and an action each); ``memory_budget``: the bytes they, a batch and the
        networks may take (the run's config: half the machine's); ``max_n_steps``: the longest n-step return."""
        budget = memory_budget
        checks.positive("learning_rate", self.learning_rate, high=1.0)
        buffer_max = max(1, int(budget // (buffers * transition_bytes(obs_size))))
        checks.integer("buffer_size", self.buffer_size, low=1)
        checks.require(self.buffer_size <= buffer_max, "buffer_size", self.buffer_size,
                       f"must be an integer in [1, {buffer_max}]: the replay buffer takes "
                       f"{buffers:g} * buffer_size * (2 * the observation size + 5) * 4 bytes, which must fit in half "
                       f"this machine's memory ({budget / 2**30:.1f} GiB)")
        checks.integer("batch_size", self.batch_size, low=1)
        checks.require(self.batch_size <= self.buffer_size, "batch_size", self.batch_size,
                       f"must be an integer in [1, agent.sac.buffer_size = {self.buffer_size}]")
        checks.number("gamma", self.gamma, low=0.0, high=1.0)
        checks.number("tau", self.tau, low=0.0, high=1.0, low_open=True)
        checks.integer("learning_starts", self.learning_starts, low=0)
        checks.integer("n_steps", self.n_steps, low=1, high=max_n_steps)
        checks.integer("train_freq", self.train_freq, low=1, high=MAX_TRAIN_FREQ)
        checks.integer("gradient_steps", self.gradient_steps, low=1, high=MAX_GRADIENT_STEPS)
        self._check_ent_coef()
        arch = self.net_arch
        check_net_arch("net_arch", arch)
        buffer = int(buffers * self.buffer_size * transition_bytes(obs_size))
        used = buffer + batch_bytes(obs_size, self.batch_size, arch)
        half = f"half this machine's memory ({budget / 2**30:.1f} GiB)"
        checks.require(used <= budget, "batch_size", self.batch_size,
                       f"a gradient step's batch and activations (~{(used - buffer) / 2**30:.1f} GiB) and the "
                       f"replay buffer must fit in {half}")
        checks.require(used + net_bytes(obs_size, arch) <= budget, "net_arch", arch,
                       f"the networks (~{net_bytes(obs_size, arch) / 2**30:.1f} GiB with gradients and Adam's "
                       "moments), "
                       f"the batch and the replay buffer must fit in {half}")

    def _check_ent_coef(self) -> None:
        allowed = f"must be 'auto', 'auto_<x>' or a number x, with x in (0, {MAX_ENT_COEF:g}]"
        value = self.ent_coef
        checks.require(isinstance(value, str), "ent_coef", value, allowed)
        if value == "auto":
            return
        number = value[len("auto_"):] if value.startswith("auto_") else value
        try:
            x = float(number)
        except ValueError:
            raise ParameterError("ent_coef", value, allowed) from None
        checks.require(math.isfinite(x) and 0 < x <= MAX_ENT_COEF, "ent_coef", value, allowed)

    def sb3_kwargs(self) -> dict:
        """Keyword arguments of SB3's SAC."""
        sac = asdict(self)
        net_arch, ent_coef = sac.pop("net_arch"), sac.pop("ent_coef")
        return {**sac, "policy_kwargs": {"net_arch": list(net_arch)},
                "ent_coef": ent_coef if ent_coef.startswith("auto") else float(ent_coef)}
