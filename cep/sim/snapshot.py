"""An episode's complete state, to go back to: what planning on the true simulator needs (like ALE's cloneState).

A :class:`Snapshot` holds an episode's history: the random generator as its reset found it, the reset's options, and
every action since, and the velocities the pursuers were commanded (and, for the PettingZoo env's learning
pursuers, what they were told). ``env.restore(snapshot)`` plays that history again, so the state it reaches is the
original's bit for bit, pymunk's contact cache and spatial index included, and stepping on from it plays exactly
what the original plays. pymunk's own ``Space.copy()`` does
not: it rebuilds the spatial index, whose pair order enters the contact solver, and a copied space bounced a pursuer
off a wall differently within three substeps in a check. The price is time: a restore costs the episode's steps so
far, each its physics only (no LIDAR, no reward, and no pursuit strategy where it declares ``memoryless = True``:
its commands depend on the situation alone, so the recorded ones are replayed; a strategy with a memory of its own is
asked again every step), and nothing when the env already holds a beginning of the history (it plays only the
rest).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Snapshot:
    """The history of one episode up to step ``t`` (:meth:`cep.sim.env.ConfinementEscapeEnv.snapshot`).

    ``rng``: the env's generator as the reset found it (before its draws); ``options``: the reset's options;
    ``actions``: (t, 2) float64, the actions stepped; ``external``: (t, m, 2) what the PettingZoo env's pursuers
    were told (:class:`cep.sim.pursuit.Commanded`), or None; ``commands``: (t, m, 2) the pursuers' commanded
    velocities; ``episode``: a token drawn at the episode's reset, so that the env that plays it continues from where
    it is without playing it again; ``fingerprint``: a digest of the state reached, which a restore checks.
    """

    rng: np.random.Generator
    options: dict
    actions: np.ndarray
    external: np.ndarray | None
    commands: np.ndarray
    episode: str
    fingerprint: str

    @property
    def t(self) -> int:
        """The step the snapshot was taken at."""
        return len(self.actions)


def state_fingerprint(t: int, done: bool, pursuer_positions: np.ndarray, pursuer_velocities: np.ndarray,
                      evader_position: np.ndarray, evader_heading: float) -> str:
    """A digest of every body's state and the step: equal exactly when the states are equal bit for bit."""
    digest = hashlib.blake2b(digest_size=16)
    digest.update(np.array((t, done), dtype=np.int64).tobytes())
    for array in (pursuer_positions, pursuer_velocities, evader_position, np.array(evader_heading)):
        digest.update(np.ascontiguousarray(array, dtype=np.float64).tobytes())
    return digest.hexdigest()
