"""The evader's observation: the paper's state (Eqs. timefactor, state) on the LIDAR's and the boundary's levels,
and the channels observation beyond the paper (the two terms side by side), each computed here and only here, in one
compiled call a step (the env writes it into its own arrays)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def time_factor(t: float, t_max: float) -> float:
    """Eq. (timefactor): t_f = (1 - t / t_max) / 2."""
    return (1.0 - t / t_max) / 2.0


@njit(cache=True)
def lidar_levels(ranges: np.ndarray, max_range: float, k_s: float) -> np.ndarray:
    """D_l = K_s * z_i / R_e (paper Section IV-B)."""
    return k_s * ranges / max_range


@njit(cache=True)
def boundary_levels(ranges: np.ndarray, max_boundary_distance: float, k_s: float) -> np.ndarray:
    """D_b = K_s * (1 - b_i / R_b), clipped to [0, K_s] (b_i > R_b is possible away from the start)."""
    return k_s * np.minimum(np.maximum(1.0 - ranges / max_boundary_distance, 0.0), 1.0)


@njit(cache=True)
def state(d_l: np.ndarray, d_b: np.ndarray, t_f: float, w_l: float, w_b: float) -> np.ndarray:
    """Eq. (state): s = t_f * (W_l * D_l + W_b * D_b) / (W_l + W_b)."""
    return t_f * (w_l * d_l + w_b * d_b) / (w_l + w_b)




@njit(cache=True)
def observation(lidar: np.ndarray, boundary_ranges: np.ndarray, max_range: float, max_boundary_distance: float,
                k_s: float, t: float, t_max: float, w_l: float, w_b: float, obs: np.ndarray, d_l: np.ndarray,
                d_b: np.ndarray) -> None:
    """One step's observation in one compiled call, written into ``obs`` (float32), ``d_l`` and ``d_b``:
    Eq. (state) on the LIDAR and boundary levels with Eq. (timefactor)."""
    d_l[:] = lidar_levels(lidar, max_range, k_s)
    d_b[:] = boundary_levels(boundary_ranges, max_boundary_distance, k_s)
    obs[:] = state(d_l, d_b, time_factor(t, t_max), w_l, w_b)


@njit(cache=True)
def channel_observation(lidar: np.ndarray, boundary_ranges: np.ndarray, max_range: float,
                        max_boundary_distance: float, k_s: float, t: float, t_max: float, obs: np.ndarray,
                        d_l: np.ndarray, d_b: np.ndarray) -> None:
    """The channels observation (beyond the paper) in one compiled call, written into ``obs`` (float32, 2 N_s + 1),
    ``d_l`` and ``d_b``: the two terms of Eq. (state) side by side instead of summed, then Eq. (timefactor)."""
    n = d_l.shape[0]
    d_l[:] = lidar_levels(lidar, max_range, k_s)
    d_b[:] = boundary_levels(boundary_ranges, max_boundary_distance, k_s)
    obs[:n] = d_l
    obs[n:2 * n] = d_b
    obs[2 * n] = time_factor(t, t_max)
