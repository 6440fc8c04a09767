"""``ConfinementEscapeEnv``: the paper's confinement escape game as a gymnasium environment."""

from __future__ import annotations

import copy
import math
import secrets
from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numba import njit

from cep.sim import checks
from cep.sim.arena import Arena, uniform_in_box
from cep.sim.geometry import Boundary, nearest_point, ray_directions, ray_ranges
from cep.sim.pursuers import min_distance_during_step, pursuer_velocities
from cep.sim.pursuit import Commanded, PaperPursuit, PursuitSituation, clip_speeds, finite_commands, pursuit_strategy
from cep.sim.observation import channel_observation, observation
from cep.sim.reward import outcome, regret, reward_value
from cep.sim.sensors import candidate_rays, cast_rays, ray_ends
from cep.sim.snapshot import Snapshot, state_fingerprint
from cep.sim.types import RewardParams, Sensed
from cep.sim.world import MAX_SUBSTEPS, TRAVEL_PER_SUBSTEP, World, evader_velocity, substeps_needed

RAY_FRAMES = ("world", "heading")
#: ``state``: Eq. (state), the two sensors summed per ray (the paper); ``channels`` (beyond the paper): D_l, D_b
#: and t_f side by side, so a pursuer's echo cannot be mistaken for a near wall; ``motion`` (beyond the paper): the
#: channels and the previous step's D_l, so that a single observation shows which way the echoes move (the
#: scaffold's comparator sees the pursuers' velocities; one LIDAR frame does not)
OBSERVATIONS = ("state", "channels", "motion")
#: limits where there is no natural one, so that nothing large is allocated or run by mistake: a step costs
#: ~1 us of physics per pursuer per substep and ~4 us per LIDAR ray cast; 1000 pursuers fill rect200 every 6 m
MAX_PURSUERS = 1000
MAX_RAYS = 3600  # 0.1 degree between rays
#: the physics steps in substeps of half a pursuer radius: below 1 mm (1/1000 of the paper's) that arithmetic
#: nears float underflow and the walls' contact tolerance (pymunk's collision slop, 0.1 m) dominates the radius
MIN_PURSUER_RADIUS = 1e-3
_OPTION_KEYS = {"evader", "pursuers"}
_PURSUER_KEYS = {"position", "heading", "speed", "sensing_radius"}


class ConfinementEscapeEnv(gym.Env):
    """An evader must escape a closed polygonal confinement patrolled by heterogeneous pursuers.

    ## Description

    The game of "Scaffolding Reflection in Reinforcement Learning Framework for Confinement Escape
    Problem" (SR2L). The evader starts at rest in a square start region Omega; ``n_pursuers``
    pursuers start uniformly in the arena outside Omega with random headings, speeds uniform in
    ``[pursuer_min_speed, pursuer_max_speed]`` and sensing radii uniform in
    ``[pursuer_sensing_radius_min, pursuer_sensing_radius]``. They patrol in straight lines,
    deflect elastically off the boundary, chase the evader at ``pursuer_max_speed`` while it is
    within their sensing radius, and resume patrol at their own speed when it is lost. Agents are
    pymunk bodies; the evader's LIDAR uses pymunk segment queries against pursuers only.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: a world-frame velocity command ``(vx, vy)``, scaled by
    ``evader_max_speed``; a command of norm > 1 is scaled back to norm 1 (the norm is clipped, not
    each component). NaN or infinite actions raise ``ValueError``.

    ## Observation Space

    ``observation="channels"`` (the default, beyond the paper): ``Box(0, k_s, (2 n_rays + 1,), float32)``, the two
    terms of Eq. (state) unsummed, ``(D_l,1..N, D_b,1..N, t_f)`` (``t_f <= 1/2``; W_l and W_b do not enter).
    ``observation="state"`` (the paper): ``Box(0, k_s / 2, (n_rays,), float32)``, Eq. (state):
    ``s_k = t_f * (W_l D_l,k + W_b D_b,k) / (W_l + W_b)``. ``observation="motion"`` (beyond the paper):
    ``Box(0, k_s, (3 n_rays + 1,), float32)``, the channels, then the previous step's ``D_l,1..N`` (at reset, the
    first step's own).

    | term | meaning |
    | --- | --- |
    | ray k | at ``2 pi k / n_rays`` counter-clockwise from +x (``"world"``) or from the heading (``"heading"``) |
    | ``D_l,k = k_s z_k / R_e`` | LIDAR: ``z_k`` the range to the first pursuer along ray k, ``R_e`` when none |
    | ``D_b,k = k_s (1 - b_k / R_b)`` | boundary: ``b_k`` the distance to it along ray k; clipped to ``[0, k_s]`` |
    | ``t_f = (1 - t / t_max) / 2`` | the time factor, Eq. (timefactor) |

    ## Rewards

    The negative of the paper's Eq. (reward) (a regret, 0 for the best move; ``reward_sign``):
    ``r = -t_f [ (1 - sum W_i) / (1 + m) r_b + r_d ]`` over the ``m`` pursuers sensed (within
    ``R_e``) when the action was chosen, ``W_i = max(0, 1 - d_i / R_e)``, ``r_d = sum_i W_i
    (V_rel,i^max dt - (d_i^{t+1} - d_i^t))``, ``r_b = Ve_max dt - (d_b^t - d_b^{t+1})`` with the
    signed boundary distance. Optional ``escape_bonus`` and ``capture_penalty`` (default 0). See
    :mod:`cep.sim.reward`.

    ## Starting State

    Drawn from ``self.np_random``; fixed exactly with ``reset(options=...)``::

        env.reset(seed=0, options={
            "evader": [x, y],                      # anywhere inside the arena
            "pursuers": [                           # replaces the random pursuers (any count)
                {"position": [x, y], "heading": rad, "speed": v, "sensing_radius": r}, ...
            ],
        })

    ``heading``, ``speed`` and ``sensing_radius`` of a pursuer are optional (drawn as usual).

    ## Episode End

    ``terminated`` on escape (the evader leaves the arena, ``info["is_success"]``) or capture
    (a pursuer comes within ``capture_radius`` during the step, ``info["captured"]``; capture wins
    a tie with escape). ``truncated`` after ``t_max`` steps (``info["timed_out"]``): the env
    truncates itself, and ``gymnasium.make`` wraps it in a ``TimeLimit`` of the same length.

    ## Arguments

    ``gymnasium.make("cep/ConfinementEscape-v1", **kwargs)``, the defaults the paper's Section V-A:
    ``arena="rect200"`` (a preset name, ``{"kind": ..., **params}``, a vertex list or a shapely
    Polygon; see :mod:`cep.sim.arena`), ``n_pursuers=30``, ``evader_max_speed=15``,
    ``pursuer_min_speed=5``, ``pursuer_max_speed=10``, ``evader_sensing_radius=15`` (R_e),
    ``pursuer_sensing_radius=10`` (R_p), ``pursuer_sensing_radius_min=None`` (= R_p),
    ``dt=0.1``, ``t_max=300``, ``capture_radius=1``, ``pursuer_radius=1``, ``n_rays=72``
    (N_s), ``lidar_weight=1`` (W_l), ``boundary_weight=1`` (W_b), ``k_s=1``,
    ``max_boundary_distance=None`` (R_b; from the polygon), ``start_center=(0, 0)``,
    ``start_size=20``, ``ray_frame="world"``, ``observation="channels"``, ``reward_sign=-1``, ``escape_bonus=0``,
    ``capture_penalty=0``, ``pursuit="paper"`` (the pursuers' strategy: a name of
    :data:`cep.sim.pursuit.STRATEGIES` or a strategy object, :mod:`cep.sim.pursuit`; each env keeps its own copy),
    ``render_mode=None`` (or ``"rgb_array"``).

    ## Version History

    * v1, cep 0.3: the default observation is ``"channels"``, the one every training run uses; the paper's Eq.
      (state) is ``observation="state"``. ``gymnasium.make("cep/ConfinementEscape-v0")`` is refused by gymnasium
      (``DeprecatedEnv``, naming v1): v0's observation is v1's ``observation="state"``.
    * v0, cep 0.1-0.2: the default observation is Eq. (state), the two sensors summed per ray.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, arena: Any = "rect200", n_pursuers: int = 30, evader_max_speed: float = 15.0,
                 pursuer_min_speed: float = 5.0, pursuer_max_speed: float = 10.0,
                 evader_sensing_radius: float = 15.0, pursuer_sensing_radius: float = 10.0,
                 pursuer_sensing_radius_min: float | None = None, dt: float = 0.1, t_max: int = 300,
                 capture_radius: float = 1.0, pursuer_radius: float = 1.0, n_rays: int = 72,
                 lidar_weight: float = 1.0, boundary_weight: float = 1.0, k_s: float = 1.0,
                 max_boundary_distance: float | None = None, start_center: Sequence[float] = (0.0, 0.0),
                 start_size: float = 20.0, ray_frame: str = "world", observation: str = "channels",
                 reward_sign: float = -1.0, escape_bonus: float = 0.0, capture_penalty: float = 0.0,
                 pursuit: Any = None, render_mode: str | None = None):
        self._settings = {k: v for k, v in locals().items() if k not in ("self", "__class__")}  # for spawn()
        checks.integer("n_pursuers", n_pursuers, low=0, high=MAX_PURSUERS)
        checks.integer("n_rays", n_rays, low=1, high=MAX_RAYS)
        checks.integer("t_max", t_max, low=1)
        for name, value in dict(evader_max_speed=evader_max_speed, pursuer_max_speed=pursuer_max_speed,
                                evader_sensing_radius=evader_sensing_radius,
                                pursuer_sensing_radius=pursuer_sensing_radius, dt=dt, capture_radius=capture_radius,
                                pursuer_radius=pursuer_radius, k_s=k_s).items():
            checks.positive(name, value)
        checks.number("pursuer_radius", pursuer_radius, low=MIN_PURSUER_RADIUS)
        checks.number("pursuer_min_speed", pursuer_min_speed, low=0.0, high=pursuer_max_speed)
        for name, value in dict(lidar_weight=lidar_weight, boundary_weight=boundary_weight,
                                escape_bonus=escape_bonus, capture_penalty=capture_penalty).items():
            checks.number(name, value, low=0.0)
        checks.require(lidar_weight + boundary_weight > 0, "lidar_weight + boundary_weight",
                       lidar_weight + boundary_weight, "must be > 0 (the state divides by it)")
        if pursuer_sensing_radius_min is None:
            pursuer_sensing_radius_min = pursuer_sensing_radius
        checks.number("pursuer_sensing_radius_min", pursuer_sensing_radius_min, low=0.0, high=pursuer_sensing_radius)
        checks.choice("ray_frame", ray_frame, RAY_FRAMES)
        checks.choice("observation", observation, OBSERVATIONS)
        checks.choice("reward_sign", reward_sign, (-1, 1))
        checks.choice("render_mode", render_mode, (None, *self.metadata["render_modes"]))
        if max_boundary_distance is not None:
            checks.positive("max_boundary_distance", max_boundary_distance)
        self.max_patrol_speed = MAX_SUBSTEPS * TRAVEL_PER_SUBSTEP * pursuer_radius / dt
        checks.require(substeps_needed(pursuer_max_speed, dt, pursuer_radius) <= MAX_SUBSTEPS, "pursuer_max_speed",
                       pursuer_max_speed, f"must be <= {self.max_patrol_speed:g} m/s with dt={dt:g} s and "
                       f"pursuer_radius={pursuer_radius:g} m (at most {MAX_SUBSTEPS} physics substeps a step)")

        self.pursuit = copy.deepcopy(pursuit_strategy(pursuit))
        # the paper's rule is one compiled call with the evader's kinematics (the paper's episodes bit for bit)
        self._paper_pursuit = type(self.pursuit) is PaperPursuit
        self.arena = Arena.build(arena, start_center, start_size)
        self.max_boundary_distance = float(max_boundary_distance or self.arena.max_boundary_distance)
        self.n_pursuers = int(n_pursuers)
        self.evader_max_speed = float(evader_max_speed)
        self.pursuer_speed_range = (float(pursuer_min_speed), float(pursuer_max_speed))
        self.pursuer_sensing_range = (float(pursuer_sensing_radius_min), float(pursuer_sensing_radius))
        # a reset's headings, patrol speeds and sensing radii, uniform in these (3, 1) columns' [low, low + span)
        lows = np.array([0.0, self.pursuer_speed_range[0], self.pursuer_sensing_range[0]])
        highs = np.array([2 * np.pi, self.pursuer_speed_range[1], self.pursuer_sensing_range[1]])
        self._draw_low, self._draw_span = lows[:, None], (highs - lows)[:, None]
        self.evader_sensing_radius = float(evader_sensing_radius)
        self.dt, self.t_max = float(dt), int(t_max)
        self.capture_radius, self.pursuer_radius = float(capture_radius), float(pursuer_radius)
        self.n_rays, self.ray_frame, self.observation = int(n_rays), ray_frame, observation
        self.lidar_weight, self.boundary_weight, self.k_s = float(lidar_weight), float(boundary_weight), float(k_s)
        self.reward_params = RewardParams(self.evader_max_speed, self.evader_sensing_radius, self.dt, self.t_max,
                                          float(reward_sign), float(escape_bonus), float(capture_penalty),
                                          self.capture_radius)
        self.render_mode = render_mode

        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        if observation == "state":
            self.observation_space = spaces.Box(0.0, self.k_s / 2, shape=(self.n_rays,), dtype=np.float32)
        else:
            high = np.append(np.full(2 * self.n_rays, self.k_s), 0.5)
            if observation == "motion":
                high = np.append(high, np.full(self.n_rays, self.k_s))
            self.observation_space = spaces.Box(0.0, high.astype(np.float32), dtype=np.float32)
        self.boundary = Boundary(self.arena.edges, ray_directions(self.n_rays))
        self.world = World(self.arena.edges, self.n_pursuers, self.pursuer_radius, self.dt)
        self._done = True  # until the first reset
        # The step's working arrays (filled in place by the compiled kernels, so no array is boxed per call)
        n = self.n_rays
        self._ray_dirs = self.boundary.directions
        self._boundary_ranges, self._d_l, self._d_b = np.zeros(n), np.zeros(n), np.zeros(n)
        self._cast_out, self._ray_ends = np.zeros(n, dtype=np.intp), np.zeros((n, 2))
        self._size_pursuer_arrays(self.n_pursuers)

    # -- episode -----------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        # the history a snapshot replays: the generator before the start's draws, the options, then every action
        self._episode, self._reset_rng, self._reset_options = secrets.token_hex(8), copy.deepcopy(self.np_random), \
            copy.deepcopy(options)
        self._actions, self._commands = [], []
        self._external = [] if isinstance(self.pursuit, Commanded) else None
        return self._start(options)

    def _start(self, options: dict):
        """The episode's start from ``self.np_random`` and the reset's ``options``."""
        unknown = set(options) - _OPTION_KEYS
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; allowed: {sorted(_OPTION_KEYS)}")
        rng = self.np_random
        # Draw the random start in full every time, so options change only what they name.
        evader = self.arena.sample_evader_position(rng)
        self.evader_heading = float(rng.uniform(0, 2 * np.pi))
        m = self.n_pursuers
        positions = self.arena.sample_pursuer_positions(rng, m, self.pursuer_radius) if m else np.zeros((0, 2))
        headings, speeds, radii = uniform_in_box(rng, self._draw_low, self._draw_span, (3, m))  # 3 rng.uniform's draws
        if "evader" in options:
            evader = self._option_point("evader", options["evader"])
        if "pursuers" in options:
            positions, headings, speeds, radii = self._option_pursuers(options["pursuers"], rng)

        self.patrol_speeds, self.sensing_radii = speeds, radii
        velocities = np.empty((len(headings), 2))
        velocities[:, 0], velocities[:, 1] = np.cos(headings) * speeds, np.sin(headings) * speeds
        m = len(positions)
        if m != self.world.n_pursuers:  # only a reset option changes the count: a world for it
            self.world = World(self.arena.edges, m, self.pursuer_radius, self.dt)
        fastest = max(self.pursuer_speed_range[1], float(speeds.max(initial=0.0)))
        # the env's draws keep every pursuer a radius clear of the walls; a reset option's positions may touch one
        self.world.place(positions, velocities, evader, fastest, clear_of_walls="pursuers" not in options)
        self._pursuer_pos, self._pursuer_vel, self._evader_pos = self.world.state()
        if len(self._chasing) != m:
            self._size_pursuer_arrays(m)
        self._chasing[:] = False
        self._n_chasing = 0
        self._evader_velocity = np.zeros(2)
        self.pursuit.start(self.arena, m)
        self.t = 0
        self._done = False
        self.evader_path = [self._evader_pos]
        obs, info = self._observe(first=True), self._info(escaped=False, captured=False, timed_out=False)
        self._last = obs.copy(), dict(info)  # what a restore to this step returns (a caller may edit its own)
        return obs, info

    def step(self, action):
        if self._done:
            raise RuntimeError("the episode is over (or never started): call reset() before step()")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {a.shape}")
        if not (math.isfinite(a[0]) and math.isfinite(a[1])):
            raise ValueError(f"action contains NaN or inf: {a.tolist()}")
        # what was sensed when the action was chosen: Eq. (reward)'s pursuers
        before, sensed_before, p_before, e_before = self._sensed, self._sensed_idx, self._pursuer_pos, self._evader_pos
        self._move(a)
        obs = self._observe()
        b = self.boundary
        regret_value, escaped, captured = _step_outcome(
            float(self.t), float(self.t_max), p_before, self._pursuer_pos, e_before, self._evader_pos, sensed_before,
            before.pursuer_velocities, before.boundary_distance, self._boundary_distance, self.evader_max_speed,
            self.evader_sensing_radius, self.dt, self.capture_radius, b.a, b.e, b.inv_ee)
        reward = reward_value(regret_value, escaped, captured, self.reward_params)
        terminated = escaped or captured
        timed_out = (not terminated) and self.t >= self.t_max
        self._done = terminated or timed_out
        info = self._info(escaped, captured, timed_out)
        self._last = obs.copy(), dict(info)  # what a restore to this step returns (a caller may edit its own)
        return obs, float(reward), terminated, timed_out, info

    def _move(self, a: np.ndarray, commanded: np.ndarray | None = None) -> None:
        """The step's motion: the pursuers' commands (``commanded``: as recorded, in a restore), the physics, the
        step count. What a restore replays."""
        self._actions.append(a.copy())
        if self._external is not None:
            self._external.append(self.pursuit.external.copy())
        if commanded is not None:
            vx, vy = evader_velocity(a, self.evader_max_speed)
            self._commanded[:] = commanded
        elif self._paper_pursuit:
            vx, vy, self._n_chasing = _commands(a, self.evader_max_speed, self._pursuer_pos, self._pursuer_vel,
                                                self.patrol_speeds, self.sensing_radii, self.pursuer_speed_range[1],
                                                self._evader_pos, self._commanded, self._chasing)
        else:
            vx, vy = evader_velocity(a, self.evader_max_speed)
            self._command_pursuers()
        self._commands.append(self._commanded.copy())
        self._evader_velocity = np.array((vx, vy))
        if vx != 0 or vy != 0:
            self.evader_heading = math.atan2(vy, vx)
        self.world.step(self._commanded, (vx, vy))
        self._pursuer_pos, self._pursuer_vel, self._evader_pos = self.world.state()
        self.t += 1
        self.evader_path.append(self._evader_pos)

    # -- snapshots ----------------------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        """The episode's complete state now (:mod:`cep.sim.snapshot`): :meth:`restore` puts it back in this env or
        in any env of the same configuration (:meth:`spawn`), and stepping on plays exactly what this env plays."""
        if not hasattr(self, "_episode"):
            raise RuntimeError("no episode to snapshot: call reset() first")
        per_pursuer = (self.t, len(self._pursuer_pos), 2)
        external = None if self._external is None else np.array(self._external, dtype=np.float64).reshape(per_pursuer)
        return Snapshot(copy.deepcopy(self._reset_rng), copy.deepcopy(self._reset_options),
                        np.array(self._actions, dtype=np.float64).reshape(self.t, 2), external,
                        np.array(self._commands, dtype=np.float64).reshape(per_pursuer), self._episode,
                        self._fingerprint())

    def restore(self, snapshot: Snapshot):
        """Put the episode back in the state of ``snapshot``; returns ``(observation, info)`` of that step, as
        ``reset`` does. It plays the snapshot's history again (only the part after this env's own step where this env
        plays the same episode and has not left its history). RuntimeError where the state reached is not the
        snapshot's: an env of another configuration."""
        if not isinstance(snapshot, Snapshot):
            raise TypeError(f"restore() takes a Snapshot (env.snapshot()), got {type(snapshot).__name__}")
        t = snapshot.t
        if not self._continues(snapshot):
            self._np_random = copy.deepcopy(snapshot.rng)
            self._episode, self._reset_rng = snapshot.episode, copy.deepcopy(snapshot.rng)
            self._reset_options = copy.deepcopy(snapshot.options)
            self._actions, self._commands = [], []
            self._external = None if snapshot.external is None else []
            self._start(copy.deepcopy(snapshot.options))
        moved = self.t < t - 1
        # a strategy whose commands are a function of the situation alone is not asked again: its commands replay
        recorded = getattr(self.pursuit, "memoryless", False)
        for k in range(self.t, t - 1):
            self._set_external(snapshot, k)
            self._move(snapshot.actions[k], snapshot.commands[k] if recorded else None)
        if self.t == t - 1:  # the last step in full, after the observation its reward and "motion" start from
            if moved:
                self._observe()
            self._set_external(snapshot, t - 1)
            self.step(snapshot.actions[t - 1])
        if self._fingerprint() != snapshot.fingerprint:
            raise RuntimeError("the snapshot does not replay in this env: it was taken in an env of another "
                               "configuration (make one with env.spawn())")
        obs, info = self._last
        return obs.copy(), dict(info)

    def spawn(self) -> ConfinementEscapeEnv:
        """A new env of this env's configuration (no episode yet): where a planner may restore snapshots of this
        env's episodes without touching them."""
        return type(self)(**self._settings)

    def _continues(self, snapshot: Snapshot) -> bool:
        """This env plays the snapshot's episode and has not left its history up to the snapshot's step."""
        if getattr(self, "_episode", None) != snapshot.episode or self.t > snapshot.t or \
                (self._done and self.t < snapshot.t):
            return False
        mine = np.array(self._actions, dtype=np.float64).reshape(self.t, 2)
        return bool(np.array_equal(mine, snapshot.actions[:self.t]))

    def _set_external(self, snapshot: Snapshot, k: int) -> None:
        if snapshot.external is not None:
            self.pursuit.external[:] = snapshot.external[k]

    def _fingerprint(self) -> str:
        return state_fingerprint(self.t, self._done, self._pursuer_pos, self._pursuer_vel, self._evader_pos,
                                 self.evader_heading)

    def _command_pursuers(self) -> None:
        """The strategy's commands for this step, each within the pursuers' speed limit Vp_max."""
        situation = PursuitSituation(self.t, self._pursuer_pos, self._pursuer_vel, self.patrol_speeds,
                                     self.sensing_radii, self.pursuer_speed_range[1], self._evader_pos,
                                     self._evader_velocity, self.dt, self.t_max, self.pursuer_radius, self.boundary,
                                     self.max_boundary_distance)
        commanded, chasing = finite_commands(*self.pursuit.commands(situation), len(self._pursuer_pos))
        self._commanded[:] = clip_speeds(commanded, self.pursuer_speed_range[1])
        self._chasing[:] = chasing
        self._n_chasing = int(chasing.sum())

    def _size_pursuer_arrays(self, m: int) -> None:
        """The step's per-pursuer working arrays, reused by every episode with ``m`` pursuers."""
        self._chasing, self._commanded = np.zeros(m, dtype=bool), np.zeros((m, 2))
        self._pursuer_dist, self._sensed_out = np.zeros(m), np.zeros(m, dtype=np.intp)

    # -- sensing -------------------------------------------------------------------------------
    def _observe(self, first: bool = False) -> np.ndarray:
        """Eq. (state) at the current step (``first``: an episode's first); also records what the evader senses
        (for reward, planner)."""
        e, b = self._evader_pos, self.boundary
        if self.ray_frame == "heading":
            self._ray_dirs = ray_directions(self.n_rays, self.evader_heading)
        d_b, nx, ny, n_sensed, n_cast, self._nearest_pursuer, finite = _sense(
            self._pursuer_pos, self._pursuer_vel, e, self._ray_dirs, b.a, b.e, b.inv_ee, self.evader_sensing_radius,
            self.pursuer_radius, self._pursuer_dist, self._boundary_ranges, self._sensed_out, self._cast_out,
            self._ray_ends)
        if not finite:  # pymunk propagates a NaN silently: stop at the first one
            raise RuntimeError("the physics produced a non-finite body state; the episode cannot continue")
        self._boundary_distance, self._nearest_boundary = d_b, np.array((nx, ny))
        self._sensed_idx = self._sensed_out[:n_sensed].copy()
        self._lidar = cast_rays(self.world, e, self._ray_ends[:n_cast], self.evader_sensing_radius,
                                self._cast_out[:n_cast], self.n_rays)
        self.rays_cast = n_cast
        self._sensed = Sensed(self.t, e, self._pursuer_pos[self._sensed_idx], self._pursuer_vel[self._sensed_idx],
                              d_b, self._nearest_boundary, self.reward_params, self.boundary)
        if self.observation != "state":
            n, motion = self.n_rays, self.observation == "motion"
            previous = self._d_l.astype(np.float32) if motion and not first else None  # before it is overwritten
            obs = np.empty(3 * n + 1 if motion else 2 * n + 1, dtype=np.float32)
            channel_observation(self._lidar, self._boundary_ranges, self.evader_sensing_radius,
                                self.max_boundary_distance, self.k_s, float(self.t), float(self.t_max),
                                obs[:2 * n + 1], self._d_l, self._d_b)
            if motion:
                obs[2 * n + 1:] = obs[:n] if previous is None else previous
            return obs
        obs = np.empty(self.n_rays, dtype=np.float32)
        observation(self._lidar, self._boundary_ranges, self.evader_sensing_radius, self.max_boundary_distance,
                    self.k_s, float(self.t), float(self.t_max), self.lidar_weight, self.boundary_weight, obs,
                    self._d_l, self._d_b)
        return obs

    # -- read-only views of the current step, for rendering, figures and tests -------------------
    @property
    def sensed(self) -> Sensed:
        """What the evader senses now: the input of the planner and of SR2L's reward estimator."""
        return self._sensed

    @property
    def evader_position(self) -> np.ndarray:
        """(2,) the evader's position now."""
        return _read_only(self._evader_pos)

    @property
    def pursuer_positions(self) -> np.ndarray:
        """(m, 2) every pursuer's position now."""
        return _read_only(self._pursuer_pos)

    @property
    def pursuer_velocities(self) -> np.ndarray:
        """(m, 2) every pursuer's velocity now (after the walls' deflection)."""
        return _read_only(self._pursuer_vel)

    @property
    def chasing(self) -> np.ndarray:
        """(m,) bool: which pursuers chased the evader during the last step (all False after reset)."""
        return _read_only(self._chasing)

    @property
    def ray_directions(self) -> np.ndarray:
        """(N_s, 2) unit vectors of the rays of the current observation (world or heading frame)."""
        return _read_only(self._ray_dirs)

    @property
    def lidar_ranges(self) -> np.ndarray:
        """(N_s,) z_k: range to the first pursuer along each ray, R_e where none."""
        return _read_only(self._lidar)

    @property
    def boundary_ranges(self) -> np.ndarray:
        """(N_s,) b_k: distance to the boundary along each ray."""
        return _read_only(self._boundary_ranges)

    @property
    def lidar_levels(self) -> np.ndarray:
        """(N_s,) D_l of the current observation."""
        return _read_only(self._d_l)

    @property
    def boundary_levels(self) -> np.ndarray:
        """(N_s,) D_b of the current observation."""
        return _read_only(self._d_b)

    def _info(self, escaped: bool, captured: bool, timed_out: bool) -> dict:
        return {
            "is_success": bool(escaped),
            "captured": bool(captured),
            "timed_out": bool(timed_out),
            "step": self.t,
            "nearest_pursuer_distance": self._nearest_pursuer,
            "n_detected": len(self._sensed_idx),
            "n_chasing": self._n_chasing,
        }

    # -- rendering -----------------------------------------------------------------------------
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; make the env with render_mode='rgb_array'")
            return None
        from cep.sim.render import draw_frame  # matplotlib only when rendering

        return draw_frame(self)

    # -- reset options ---------------------------------------------------------------------------
    def _option_point(self, name: str, value) -> np.ndarray:
        try:
            point = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"reset option {name} must be [x, y], got {value!r}") from None
        if point.shape != (2,) or not np.all(np.isfinite(point)):
            raise ValueError(f"reset option {name} must be two finite numbers [x, y], got {value!r}")
        if not self.boundary.contains(point):
            raise ValueError(f"reset option {name} {point.tolist()} is outside the arena")
        return point

    def _option_pursuers(self, entries, rng: np.random.Generator):
        if not isinstance(entries, (list, tuple)):
            raise ValueError(f"reset option pursuers must be a list of dicts, got {type(entries).__name__}")
        positions, headings, speeds, radii = [], [], [], []
        for i, entry in enumerate(entries):
            if not isinstance(entry, dict) or "position" not in entry:
                raise ValueError(f"reset option pursuers[{i}] must be a dict with a 'position', got {entry!r}")
            unknown = set(entry) - _PURSUER_KEYS
            if unknown:
                raise ValueError(f"reset option pursuers[{i}]: unknown key(s) {sorted(unknown)}; "
                                 f"allowed: {sorted(_PURSUER_KEYS)}")
            positions.append(self._option_point(f"pursuers[{i}].position", entry["position"]))
            heading = entry.get("heading", rng.uniform(0, 2 * np.pi))
            speed = entry.get("speed", rng.uniform(*self.pursuer_speed_range))
            radius = entry.get("sensing_radius", rng.uniform(*self.pursuer_sensing_range))
            checks.number(f"reset option pursuers[{i}].heading", heading)
            checks.number(f"reset option pursuers[{i}].speed", speed, low=0.0, high=self.max_patrol_speed)
            checks.number(f"reset option pursuers[{i}].sensing_radius", radius, low=0.0)
            headings.append(heading), speeds.append(speed), radii.append(radius)
        return (np.reshape(positions, (-1, 2)), np.asarray(headings, float), np.asarray(speeds, float),
                np.asarray(radii, float))


def make_env(**kwargs) -> gym.Env:
    """The registered entry point: the env under a ``TimeLimit`` of its own ``t_max`` steps."""
    env = ConfinementEscapeEnv(**kwargs)
    return gym.wrappers.TimeLimit(env, max_episode_steps=env.t_max)


def _read_only(array: np.ndarray) -> np.ndarray:
    view = array.view()
    view.flags.writeable = False
    return view


@njit(cache=True)
def _commands(action, evader_max_speed, positions, velocities, patrol_speeds, sensing_radii, chase_speed, evader,
              commanded, chasing):
    """The step's commanded velocities in one compiled call: the evader's (Eqs. 3-4), returned as (vx, vy), and the
    pursuers' (Eqs. 1-2), written into ``commanded`` and ``chasing``; also the number chasing."""
    c, ch = pursuer_velocities(positions, velocities, patrol_speeds, sensing_radii, chase_speed, evader)
    commanded[:] = c
    chasing[:] = ch
    v = evader_velocity(action, evader_max_speed)
    return v[0], v[1], int(ch.sum())


@njit(cache=True)
def _sense(pursuers, velocities, evader, directions, edge_starts, edge_vectors, inv_edge_sq, max_range,
           pursuer_radius, distances, ranges, sensed, cast, ends):
    """What the evader senses, in one compiled call, written into the given arrays: pursuer ``distances``,
    boundary ``ranges`` along the rays, the indices of the pursuers within R_e (``sensed``), of the LIDAR rays to
    cast (``cast``) and their far ends (``ends``). Returns (signed d_b, nearest boundary x, y, number sensed, number
    of rays to cast, nearest pursuer distance, whether every body state is finite)."""
    m = pursuers.shape[0]
    finite = math.isfinite(evader[0]) and math.isfinite(evader[1])
    offsets = np.empty((m, 2))
    nearest, n_sensed = np.inf, 0
    for i in range(m):
        finite = finite and math.isfinite(pursuers[i, 0] + pursuers[i, 1] + velocities[i, 0] + velocities[i, 1])
        offsets[i, 0], offsets[i, 1] = pursuers[i, 0] - evader[0], pursuers[i, 1] - evader[1]
        distances[i] = math.sqrt(offsets[i, 0] ** 2 + offsets[i, 1] ** 2)
        nearest = min(nearest, distances[i])
        if distances[i] <= max_range:
            sensed[n_sensed] = i
            n_sensed += 1
    dist, nx, ny, inside = nearest_point(evader[0], evader[1], edge_starts, edge_vectors, inv_edge_sq)
    ray_ranges(evader[0], evader[1], directions, edge_starts, edge_vectors, ranges)
    rays = candidate_rays(directions, offsets, distances, max_range, pursuer_radius)
    cast[:rays.shape[0]] = rays
    ray_ends(evader, directions, max_range, rays, ends)
    return dist if inside else -dist, nx, ny, n_sensed, rays.shape[0], nearest, finite


@njit(cache=True)
def _step_outcome(t_next, t_max, p_before, p_after, e_before, e_after, sensed_idx, sensed_velocities, d_b_before,
                  d_b_after, evader_max_speed, max_range, dt, capture_radius, edge_starts, edge_vectors, inv_edge_sq):
    """(regret, escaped, captured) of the step, in one compiled call: Eq. (reward) over the pursuers sensed when
    the action was chosen; capture over all pursuers during the step; escape on the step's path."""
    r = regret(t_next, t_max, e_before, e_after, p_before[sensed_idx], p_after[sensed_idx], sensed_velocities,
               d_b_before, d_b_after, evader_max_speed, max_range, dt)
    escaped, captured = outcome(min_distance_during_step(p_before, p_after, e_before, e_after), capture_radius,
                                d_b_after >= 0, e_before, e_after, edge_starts, edge_vectors, inv_edge_sq)
    return r, escaped, captured
