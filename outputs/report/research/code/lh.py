"""Research: SR2L deployed, and long-horizon formulations of SR2L / IAC (imports ``cep``, edits none of it).

Everything here is one switch of :class:`LHConfig`, so each idea can be ported into the package as a
config value later:

* ``reward``: ``estimator`` (the package: the buffer gets the one-step estimate r_r, the penalised
  r_r - |r_p - r_r| on take-overs, with the actor's action) | ``env`` (true transitions: the executed
  action, the planner's on a take-over, with the env's real reward, terminal step included).
* ``capture_penalty``: agent-side training reward wrapper, added on capture only.
  ``0``: none; a number c: ``-c``; ``"horizon"``: ``-P(t)``, the discounted regret of standing still
  from step t to the time-out, P(t) = sum_{k=t+1}^{t_max} gamma^(k-t-1) * t_f(k) * Ve_max * dt,
  t_f(k) = (1 - k / t_max) / 2.
* ``gamma``, ``n_steps`` (SB3's NStepReplayBuffer).
* ``train_env``: ``default`` (V' = R' = 1.5, 30 pursuers) | ``table`` (one env per Table 1 cell, a
  cell drawn per episode) | ``cell:V,R,M`` (one Table 1 cell).
* ``counterfactuals`` K: K extra actions per visited state stored in a side buffer, labelled
  without stepping the sim (see :meth:`LHMixin._counterfactual_labels`).
* ``frames``: 1 | 2 (gymnasium's FrameStackObservation: previous and current state).
* ``agent``: ``sr2l`` | ``iac`` (plain SAC, no scaffold).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Callable, Sequence

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import NStepReplayBuffer, ReplayBuffer, ReplayBufferSamples
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv

import cep
from cep.config import Config, ScaffoldConfig
from cep.evaluate import Episode, summarise
from cep.planner import PotentialField
from cep.reward import _predicted_regret, predict_reward
from cep.sr2l import SR2L, percentage_difference, planner_takes_over

# ----------------------------------------------------------------------------------------------
# Table 1 cells
# ----------------------------------------------------------------------------------------------
RATIOS = [(1, 1), (1, 2), (1.5, 1.5), (2, 1), (2, 2)]
PURSUERS = [10, 20, 30, 40, 50]
ALL_CELLS = [(v, r, m) for (v, r) in RATIOS for m in PURSUERS]
SCREEN_CELLS = [(1, 1, 50), (1, 1, 20), (1.5, 1.5, 30), (2, 2, 50)]
DEFAULT_CELL = (1.5, 1.5, 30)


def cell_kwargs(v: float, r: float, m: int, **env) -> dict:
    """The env kwargs of a Table 1 cell (SPEC 4: Vp_max = 15 / V', R_e = 10 R'); ``env`` overrides EnvConfig."""
    cfg = Config(pursuers=m, speed_ratio=v, sensing_ratio=r)
    if env:
        from dataclasses import replace

        cfg = replace(cfg, env=replace(cfg.env, **env))
    return cfg.env_kwargs()


def cell_name(cell) -> str:
    v, r, m = cell
    return f"v{v:g}_r{r:g}_m{m}"


# ----------------------------------------------------------------------------------------------
# Config
# ----------------------------------------------------------------------------------------------
@dataclass
class LHConfig:
    agent: str = "sr2l"  # sr2l | iac
    reward: str = "estimator"  # estimator (package SR2L) | env (executed action, env's real reward)
    gamma: float = 0.001
    n_steps: int = 1  # n-step returns (SB3 NStepReplayBuffer)
    capture_penalty: str = "0"  # "0" | a number | "horizon"
    train_env: str = "default"  # default | table | cell:V,R,M
    counterfactuals: int = 0  # K extra actions per state (side buffer)
    cf_noise: float = 0.3  # std of the perturbations of the actor's action
    frames: int = 1  # 1 | 2 stacked observations
    imitate: float = 0.0  # lambda of a behaviour-cloning step towards the planner's action on take-over states (SR2L)
    timeout: str = "bootstrap"  # bootstrap (SB3: the time-out is not a terminal) | terminal
    beta: float = 10.0
    learning_rate: float = 3e-4
    batch_size: int = 256
    train_freq: int = 1
    gradient_steps: int = 1
    buffer_size: int = 100_000
    learning_starts: int = 1000
    net_arch: list = field(default_factory=lambda: [64, 64])
    seed: int = 0
    wall_budget_s: float = 900.0  # training stops after this many seconds (or ...)
    max_episodes: int = 10**9  # ... after this many episodes
    max_steps: int = 10**9  # ... or after this many env steps
    eval_every: int = 0  # episodes between actor-alone evaluations (0: none) ...
    eval_episodes: int = 100  # ... on this many seeds of the bank, in eval_cell
    eval_cell: str = "1.5,1.5,30"

    def __post_init__(self):
        assert self.agent in ("sr2l", "iac"), self.agent
        assert self.reward in ("estimator", "env"), self.reward
        assert self.agent == "sr2l" or self.reward == "env", "IAC stores the env's reward by construction"
        assert self.frames in (1, 2)
        assert self.timeout in ("bootstrap", "terminal")
        assert self.imitate == 0 or self.agent == "sr2l", "imitate distils the scaffold: SR2L only"
        self.capture_penalty = str(self.capture_penalty)
        if self.capture_penalty != "horizon":
            float(self.capture_penalty)


def parse_cell(text: str):
    v, r, m = text.split(",")
    return float(v), float(r), int(m)


# ----------------------------------------------------------------------------------------------
# Env side: wrappers used for training only, and the factory shared with evaluation
# ----------------------------------------------------------------------------------------------
def horizon_penalty(t: int, gamma: float, t_max: int, ve_max: float, dt: float) -> float:
    """P(t) = sum_{k=t+1}^{t_max} gamma^(k-t-1) * t_f(k) * Ve_max * dt: standing still until the time-out."""
    k = np.arange(t + 1, t_max + 1)
    return float(np.sum(gamma ** (k - t - 1) * (1.0 - k / t_max) / 2.0) * ve_max * dt)


class CapturePenalty(gym.Wrapper):
    """Agent-side: on capture at step t (``info['step']``) the reward gets ``- penalty(t)``."""

    def __init__(self, env, penalty: Callable[[int], float]):
        super().__init__(env)
        self.penalty = penalty

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if info.get("captured"):
            reward = reward - self.penalty(int(info["step"]))
        return obs, reward, terminated, truncated, info


class TimeoutTerminal(gym.Wrapper):
    """Report the time-out as ``terminated`` (no bootstrap from the t_max state: the game ends there)."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if truncated and not terminated:
            terminated, truncated = True, False
        return obs, reward, terminated, truncated, info


class CellMixture(gym.Wrapper):
    """One env per cell; each reset draws a cell (own RNG), so ``self.unwrapped`` is the current cell's env."""

    def __init__(self, cell_kwargs_list: Sequence[dict], seed: int = 0):
        self.cells = [gym.make(cep.ENV_ID, **kw) for kw in cell_kwargs_list]
        shapes = {c.observation_space.shape for c in self.cells}
        assert len(shapes) == 1, f"cells disagree on the observation shape: {shapes}"
        super().__init__(self.cells[0])
        self._rng = np.random.default_rng(seed)
        self.cell_index = 0

    def reset(self, *, seed=None, options=None):
        if seed is not None:  # seed every cell's env once, deterministically
            self._rng = np.random.default_rng(seed)
            for i, c in enumerate(self.cells):
                c.reset(seed=seed * 1000 + i)
        self.cell_index = int(self._rng.integers(len(self.cells)))
        self.env = self.cells[self.cell_index]
        return self.env.reset(options=options)


def base_env_factory(lh: LHConfig, seed: int = 0) -> Callable[[], gym.Env]:
    """The training env without the agent-side wrappers: default env, one cell, or the table mixture."""
    if lh.train_env == "table":
        kws = [cell_kwargs(*c) for c in ALL_CELLS]
        return lambda: CellMixture(kws, seed)
    cell = DEFAULT_CELL if lh.train_env == "default" else parse_cell(lh.train_env.split(":", 1)[1])
    kw = cell_kwargs(*cell)
    return lambda: gym.make(cep.ENV_ID, **kw)


def observation_wrap(env: gym.Env, frames: int) -> gym.Env:
    """What the policy sees: the env's state, or the last ``frames`` states stacked (shape (frames, N_s))."""
    return gym.wrappers.FrameStackObservation(env, frames) if frames > 1 else env


def penalty_function(lh: LHConfig, kw: dict) -> Callable[[int], float] | None:
    if lh.capture_penalty == "horizon":
        return lambda t: horizon_penalty(t, lh.gamma, kw["t_max"], kw["evader_max_speed"], kw["dt"])
    c = float(lh.capture_penalty)
    return (lambda t: c) if c else None


def make_train_vec_env(lh: LHConfig) -> DummyVecEnv:
    base = base_env_factory(lh, lh.seed)
    penalty = penalty_function(lh, cell_kwargs(*DEFAULT_CELL))  # t_max, Ve_max, dt are the same in every cell

    def factory():
        env = Monitor(base(), info_keywords=("is_success", "captured", "timed_out"))
        if penalty is not None:
            env = CapturePenalty(env, penalty)
        if lh.timeout == "terminal":
            env = TimeoutTerminal(env)
        return observation_wrap(env, lh.frames)

    venv = DummyVecEnv([factory])
    venv.seed(lh.seed)
    return venv


# ----------------------------------------------------------------------------------------------
# Counterfactual side buffer
# ----------------------------------------------------------------------------------------------
def _cat(a, b):
    return th.cat([a, b], dim=0)


class SideBufferMixin:
    """A replay buffer with a plain one-step side buffer (counterfactual transitions).

    ``sample`` draws from the union uniformly (the side share is its share of the stored
    transitions); the side part's ``discounts`` are gamma (one step)."""

    def __init__(self, *args, side_size: int = 0, side_gamma: float = 0.99, **kwargs):
        super().__init__(*args, **kwargs)
        self.side = ReplayBuffer(side_size, self.observation_space, self.action_space, device=self.device,
                                 n_envs=self.n_envs, handle_timeout_termination=self.handle_timeout_termination)
        self.side_gamma = side_gamma

    def sample(self, batch_size, env=None):
        n_main, n_side = self.size() * self.n_envs, self.side.size() * self.n_envs
        k = int(np.random.binomial(batch_size, n_side / (n_main + n_side))) if n_side else 0
        k = min(k, batch_size - 1)
        main = super().sample(batch_size - k, env)
        if k == 0:
            return main
        side = self.side.sample(k, env)
        if main.discounts is None:  # plain one-step main buffer: SAC uses gamma for every sample
            discounts = None
        else:  # n-step main buffer: per-sample discounts; the side's are one step
            discounts = _cat(main.discounts, th.full_like(side.rewards, self.side_gamma))
        return ReplayBufferSamples(_cat(main.observations, side.observations), _cat(main.actions, side.actions),
                                   _cat(main.next_observations, side.next_observations),
                                   _cat(main.dones, side.dones), _cat(main.rewards, side.rewards), discounts)


class SideReplayBuffer(SideBufferMixin, ReplayBuffer):
    pass


class SideNStepReplayBuffer(SideBufferMixin, NStepReplayBuffer):
    pass


# ----------------------------------------------------------------------------------------------
# The learners
# ----------------------------------------------------------------------------------------------
def estimate(sensed, action, boundary, params) -> tuple[float, bool, bool]:
    """:func:`cep.reward.predict_reward` plus its predicted escape / capture flags."""
    r, escaped, captured = _predicted_regret(
        float(sensed.t + 1), float(params.t_max), sensed.evader_position, sensed.pursuer_positions,
        sensed.pursuer_velocities, sensed.boundary_distance, np.asarray(action, dtype=np.float64),
        params.evader_max_speed, params.evader_sensing_radius, params.dt, params.capture_radius,
        boundary.a, boundary.e, boundary.inv_ee)
    reward = params.sign * r + (params.escape_bonus if escaped else 0.0) - (params.capture_penalty if captured else 0.0)
    return reward, bool(escaped), bool(captured)


class LHMixin:
    """The long-horizon switches on top of SAC (IAC) or SR2L. ``lh`` is an :class:`LHConfig`."""

    lh: LHConfig

    def _setup_lh(self, lh: LHConfig, penalty):
        self.lh = lh
        self._penalty = penalty
        self._cf_rng = np.random.default_rng(lh.seed + 12345)
        self._cf_pending = None
        self._cf_time = 0.0
        self._cf_stored = 0

    def _units(self):
        return [e.unwrapped for e in self.env.envs]  # no cache: under CellMixture the cell changes per episode

    _inner_envs = _units  # SR2L reads the sensed state through this

    # -- counterfactuals: computed before the step (from what the evader senses), stored after it --------
    def _counterfactual_actions(self, actor_action: np.ndarray, planner_action: np.ndarray,
                                executed: np.ndarray) -> np.ndarray:
        """K actions, cycling through: the one of {actor's, planner's} that was not executed (the
        planner's when they coincide), a perturbation N(0, cf_noise) of the actor's, a uniform sample."""
        k = self.lh.counterfactuals
        other = planner_action if np.array_equal(executed, actor_action) else actor_action
        out = np.empty((k, 2), dtype=np.float32)
        for j in range(k):
            kind = j % 3
            if kind == 0:
                out[j] = other
            elif kind == 1:
                out[j] = np.clip(actor_action + self._cf_rng.normal(0, self.lh.cf_noise, 2), -1, 1)
            else:
                out[j] = self._cf_rng.uniform(-1, 1, 2)
        return out

    def _prepare_counterfactuals(self, actor_action: np.ndarray, executed: np.ndarray) -> None:
        t0 = time.perf_counter()
        pending = []
        for i, env in enumerate(self._units()):
            sensed = env.sensed
            a_p = self._planner.action(sensed)
            acts = self._counterfactual_actions(actor_action[i], a_p, executed[i])
            r_exec, _, _ = estimate(sensed, executed[i], env.boundary, env.reward_params)
            labels = [estimate(sensed, a, env.boundary, env.reward_params) for a in acts]
            pending.append((acts, r_exec, labels, sensed.t))
        self._cf_pending = pending
        self._cf_time += time.perf_counter() - t0

    def _counterfactual_labels(self, r_env, done, r_exec, label, t):
        """(reward, done) of a counterfactual action, or None to skip it.

        reward=estimator: its one-step estimate, done only where it predicts a capture/escape.
        reward=env: predicted capture -> done, estimate - P(t+1); predicted escape -> done, estimate;
        otherwise the executed transition corrected by the estimator's one-step difference,
        r_env + (r_est(a_k) - r_est(a_exec)), same next state and done flag (skipped when the executed
        step ended the episode, which the counterfactual is not predicted to do).
        """
        r_k, esc, cap = label
        pen = self._penalty(t + 1) if (self._penalty is not None and cap) else 0.0
        if self.lh.reward == "estimator":
            return r_k - pen, (esc or cap)
        if cap or esc:
            return r_k - pen, True
        if done:
            return None
        return r_env + (r_k - r_exec), False

    def _store_counterfactuals(self, new_obs, reward, dones, infos) -> None:
        t0 = time.perf_counter()
        side = self.replay_buffer.side
        for i, (acts, r_exec, labels, t) in enumerate(self._cf_pending):
            timeout = infos[i].get("TimeLimit.truncated", False)
            terminal_done = bool(dones[i]) and not timeout
            next_obs = new_obs[i]
            if dones[i] and infos[i].get("terminal_observation") is not None:
                next_obs = infos[i]["terminal_observation"]
            for a, lab in zip(acts, labels):
                out = self._counterfactual_labels(float(reward[i]), terminal_done, r_exec, lab, t)
                if out is None:
                    continue
                r, d = out
                info = [{"TimeLimit.truncated": bool(timeout and not d)}]
                side.add(self._last_obs[i:i + 1], next_obs[None], self.policy.scale_action(a[None]),
                         np.array([r], dtype=np.float32), np.array([d]), info)
                self._cf_stored += 1
        self._cf_pending = None
        self._cf_time += time.perf_counter() - t0

    # -- SAC hooks ---------------------------------------------------------------------------------
    def _sample_action(self, learning_starts, action_noise=None, n_envs=1):
        action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)
        if self.lh.counterfactuals:
            actor = action if self.lh.agent == "iac" else self._actor_action
            self._prepare_counterfactuals(actor, action)
        return action, buffer_action

    def _store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos):
        if self._cf_pending is not None:
            self._store_counterfactuals(new_obs, reward, dones, infos)
        if self.lh.reward == "env":  # true transitions: the executed action with the env's reward
            OffPolicyAlgorithm._store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos)
        else:
            super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)

    def _excluded_save_params(self):
        return super()._excluded_save_params() + ["_penalty", "_cf_rng", "_cf_pending", "_planner"]


class LHSAC(LHMixin, SAC):
    """IAC: plain SAC (no scaffold) with the long-horizon switches."""

    def __init__(self, policy, env, lh: LHConfig, penalty=None, **kwargs):
        self._setup_lh(lh, penalty)
        self._planner = PotentialField()
        super().__init__(policy, env, **kwargs)


class LHSR2L(LHMixin, SR2L):
    """SR2L with the long-horizon switches (reward=env stores the executed action: scaffold.store_action=executed)."""

    def __init__(self, policy, env, lh: LHConfig, penalty=None, **kwargs):
        self._setup_lh(lh, penalty)
        scaffold = ScaffoldConfig(beta=lh.beta, store_action="executed" if lh.reward == "env" else "actor")
        super().__init__(policy, env, scaffold=scaffold, **kwargs)
        self._planner = self.planner

    def choose(self, actor_action):
        self._actor_action = actor_action.copy()
        return super().choose(actor_action)

    # -- imitate: distil the scaffold's take-overs into the actor --------------------------------
    def _setup_model(self):
        super()._setup_model()
        n = self.lh.buffer_size if self.lh.imitate else 1
        self._im_obs = np.zeros((n,) + self.observation_space.shape, dtype=np.float32)
        self._im_act = np.zeros((n, 2), dtype=np.float32)
        self._im_pos, self._im_full = 0, False

    def _store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos):
        if self.lh.imitate and self._choice is not None:
            for i in np.flatnonzero(self._choice.takeover):
                self._im_obs[self._im_pos] = self._last_obs[i]
                self._im_act[self._im_pos] = self._choice.planner_action[i]
                self._im_pos = (self._im_pos + 1) % len(self._im_obs)
                self._im_full = self._im_full or self._im_pos == 0
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        super().train(gradient_steps, batch_size)
        n = len(self._im_obs) if self._im_full else self._im_pos
        if not self.lh.imitate or n < batch_size:
            return
        for _ in range(gradient_steps):
            idx = np.random.randint(0, n, batch_size)
            obs = th.as_tensor(self._im_obs[idx], device=self.device)
            target = th.as_tensor(self.policy.scale_action(self._im_act[idx]), device=self.device)
            loss = self.lh.imitate * ((self.actor(obs, deterministic=True) - target) ** 2).sum(dim=1).mean()
            self.actor.optimizer.zero_grad()
            loss.backward()
            self.actor.optimizer.step()
        self.logger.record("train/imitation_loss", loss.item())

    def _excluded_save_params(self):
        return super()._excluded_save_params() + ["_im_obs", "_im_act"]


# ----------------------------------------------------------------------------------------------
# Training
# ----------------------------------------------------------------------------------------------
class BudgetCallback(BaseCallback):
    """Per-episode rows; stops at the wall budget or the episode budget; optional periodic evaluations."""

    def __init__(self, lh: LHConfig, on_eval: Callable | None = None):
        super().__init__()
        self.lh, self.on_eval = lh, on_eval
        self.rows, self.evals = [], []
        self.eval_wall = 0.0

    def _on_training_start(self):
        self.t0 = time.perf_counter()

    def train_wall(self):
        return time.perf_counter() - self.t0 - self.eval_wall

    def _on_step(self) -> bool:
        for done, info in zip(self.locals["dones"], self.locals["infos"]):
            if done and "episode" in info:
                self.rows.append({"episode": len(self.rows) + 1, "steps": int(info["episode"]["l"]),
                                  "reward": float(info["episode"]["r"]), "escaped": bool(info["is_success"]),
                                  "captured": bool(info["captured"]), "timed_out": bool(info["timed_out"]),
                                  "num_timesteps": int(self.num_timesteps), "wall_s": round(self.train_wall(), 2)})
                if len(self.rows) % 50 == 0:
                    last = self.rows[-50:]
                    print(f"episode {len(self.rows)} steps {self.num_timesteps} wall {self.train_wall():.0f}s "
                          f"train escape {np.mean([r['escaped'] for r in last]):.2f} "
                          f"capture {np.mean([r['captured'] for r in last]):.2f}", flush=True)
                if self.on_eval and self.lh.eval_every and len(self.rows) % self.lh.eval_every == 0:
                    t = time.perf_counter()
                    self.evals.append({"episode": len(self.rows), "num_timesteps": int(self.num_timesteps),
                                       "wall_s": round(self.train_wall(), 2), **self.on_eval(self.model)})
                    self.eval_wall += time.perf_counter() - t
        if (self.train_wall() >= self.lh.wall_budget_s or len(self.rows) >= self.lh.max_episodes
                or self.num_timesteps >= self.lh.max_steps):
            return False
        return True


def build_model(lh: LHConfig, venv):
    penalty = penalty_function(lh, cell_kwargs(*DEFAULT_CELL))
    kwargs = dict(policy="MlpPolicy", env=venv, seed=lh.seed, device="cpu", verbose=0,
                  learning_rate=lh.learning_rate, buffer_size=lh.buffer_size, batch_size=lh.batch_size,
                  gamma=lh.gamma, learning_starts=lh.learning_starts, train_freq=lh.train_freq,
                  gradient_steps=lh.gradient_steps, policy_kwargs={"net_arch": list(lh.net_arch)})
    if lh.counterfactuals:
        kwargs["replay_buffer_class"] = SideNStepReplayBuffer if lh.n_steps > 1 else SideReplayBuffer
        rb = {"side_size": lh.buffer_size * lh.counterfactuals, "side_gamma": lh.gamma}
        if lh.n_steps > 1:
            rb.update(n_steps=lh.n_steps, gamma=lh.gamma)
        kwargs["replay_buffer_kwargs"] = rb
    else:
        kwargs["n_steps"] = lh.n_steps
    cls = LHSR2L if lh.agent == "sr2l" else LHSAC
    return cls(lh=lh, penalty=penalty, **kwargs)


def train(lh: LHConfig, on_eval: Callable | None = None):
    """Train under ``lh``; returns (model, info dict, callback)."""
    th.set_num_threads(1)
    venv = make_train_vec_env(lh)
    model = build_model(lh, venv)
    cb = BudgetCallback(lh, on_eval)
    t0 = time.perf_counter()
    model.learn(total_timesteps=10**9, callback=cb, log_interval=10**9)
    wall = time.perf_counter() - t0 - cb.eval_wall
    rows = cb.rows
    info = {"config": asdict(lh), "episodes": len(rows), "num_timesteps": int(model.num_timesteps),
            "train_wall_s": round(wall, 1), "eval_wall_s": round(cb.eval_wall, 1),
            "steps_per_s": round(model.num_timesteps / wall, 1),
            "counterfactual_s_per_step": (model._cf_time / model.num_timesteps) if lh.counterfactuals else 0.0,
            "counterfactuals_stored": model._cf_stored}
    if rows:
        last = rows[-100:]
        info["train_last100"] = {k: float(np.mean([r[k] for r in last])) for k in ("escaped", "captured", "timed_out")}
    if hasattr(model, "pop_scaffold_stats"):
        info["takeover_rate_last"] = model.pop_scaffold_stats().get("takeover_rate")
    return model, info, cb


# ----------------------------------------------------------------------------------------------
# Evaluation: policies and the paired-seed-bank loop (any observation wrapper)
# ----------------------------------------------------------------------------------------------
class ActorPolicy:
    def __init__(self, model):
        self.model = model

    def __call__(self, obs, envs):
        return self.model.predict(obs, deterministic=True)[0]


class PlannerPolicy:
    def __init__(self, planner: PotentialField | None = None):
        self.planner = planner or PotentialField()

    def __call__(self, obs, envs):
        return np.stack([self.planner.action(env.unwrapped.sensed) for env in envs])


class DeployedSR2L:
    """The policy Algorithm 1 executes at test time (SPEC 3, revised): the actor's deterministic action,
    replaced by the planner's where D_f = (r_r - r_p) / |r_p + eps| * 100 < -beta (one-step estimates).
    Counts the take-overs (``takeover_rate``)."""

    def __init__(self, model, beta: float = 10.0, epsilon: float = 1e-6, planner: PotentialField | None = None):
        self.model, self.beta, self.epsilon = model, beta, epsilon
        self.planner = planner or PotentialField()
        self.steps = self.takeovers = 0

    def __call__(self, obs, envs):
        actions = np.array(self.model.predict(obs, deterministic=True)[0], dtype=np.float32)
        for i, env in enumerate(envs):
            u = env.unwrapped
            sensed = u.sensed
            a_p = self.planner.action(sensed)
            r_r = predict_reward(sensed, actions[i], u.boundary, u.reward_params)
            r_p = predict_reward(sensed, a_p, u.boundary, u.reward_params)
            if planner_takes_over(percentage_difference(r_r, r_p, self.epsilon), self.beta):
                actions[i] = a_p
                self.takeovers += 1
        self.steps += len(envs)
        return actions

    @property
    def takeover_rate(self) -> float:
        return self.takeovers / self.steps if self.steps else 0.0


def play(env_kwargs: dict, policy, seeds: Sequence[int], frames: int = 1, batch: int = 64) -> list[Episode]:
    """``cep.evaluate.run_episodes`` with an observation wrapper (frames > 1); same seeds, same episodes."""
    if frames == 1:
        from cep.evaluate import run_episodes

        return run_episodes(env_kwargs, policy, seeds, batch)
    envs = [observation_wrap(gym.make(cep.ENV_ID, **env_kwargs), frames) for _ in range(min(batch, len(seeds)))]
    obs = np.zeros((len(envs),) + envs[0].observation_space.shape, dtype=np.float32)
    results, queue = {}, list(enumerate(seeds))
    slot_job = [None] * len(envs)
    totals, steps = np.zeros(len(envs)), np.zeros(len(envs), dtype=int)

    def start(slot):
        if not queue:
            slot_job[slot] = None
            return
        k, seed = queue.pop(0)
        slot_job[slot] = (k, int(seed))
        obs[slot], _ = envs[slot].reset(seed=int(seed))
        totals[slot], steps[slot] = 0.0, 0

    for s in range(len(envs)):
        start(s)
    while any(j is not None for j in slot_job):
        live = [s for s, j in enumerate(slot_job) if j is not None]
        actions = policy(obs[live], [envs[s] for s in live])
        for s, a in zip(live, actions):
            obs[s], reward, terminated, truncated, info = envs[s].step(a)
            totals[s] += reward
            steps[s] += 1
            if terminated or truncated:
                k, seed = slot_job[s]
                results[k] = Episode(seed, int(steps[s]), info["is_success"], info["captured"], info["timed_out"],
                                     float(totals[s]))
                start(s)
    for e in envs:
        e.close()
    return [results[k] for k in range(len(seeds))]


def evaluate_cell(policy, cell, episodes: int, frames: int = 1, first_seed: int = 1_000_000) -> dict:
    from cep.evaluate import seed_bank

    t0 = time.perf_counter()
    if hasattr(policy, "steps"):
        policy.steps = policy.takeovers = 0
    eps = play(cell_kwargs(*cell), policy, seed_bank(first_seed, episodes), frames)
    out = summarise(eps)
    out["cell"] = list(cell)
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    if hasattr(policy, "takeover_rate"):
        out["takeover_rate"] = policy.takeover_rate
    out["outcomes"] = "".join("E" if e.escaped else ("C" if e.captured else "T") for e in eps)
    out["steps"] = [e.steps for e in eps]
    return out
