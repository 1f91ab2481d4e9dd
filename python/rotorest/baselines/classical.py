"""The classical-model baseline of the thesis (eq. 1.1-1.2), from the same PMU phasors.

    E'∠δ = V∠θ_V + j·X'·I∠θ_I          (1.1)
    ω(t) ≈ 1 + (δ(t) - δ(t-1)) / (ω0·Δt)   in per unit          (1.2)

with V and I the positive-sequence voltage at the PMU bus and the current the plant injects into
it, and X' the plant's transient reactance *plus* its step-up transformer's, both in per unit on the
PMU's base (with the PMU on the EHV side the transformer's reactance adds to X', PARAMETERS.md).
"""

from __future__ import annotations

import numpy as np

_A = np.exp(2j * np.pi / 3)


def positive_sequence(mag_abc: np.ndarray, ang_abc_rad: np.ndarray) -> np.ndarray:
    """Positive-sequence phasor (complex, per unit) from per-phase magnitudes and angles.

    ``mag_abc`` and ``ang_abc_rad`` have shape (..., 3) in phase order a, b, c.
    """
    phasors = np.asarray(mag_abc) * np.exp(1j * np.asarray(ang_abc_rad))
    return (phasors[..., 0] + _A * phasors[..., 1] + _A**2 * phasors[..., 2]) / 3.0


def classical_rotor_angle_rad(
    v_pos: np.ndarray, i_plant_pos: np.ndarray, x_transient_pu: float
) -> np.ndarray:
    """δ(t) of eq. 1.1, unwrapped along the last axis so it keeps counting past ±π."""
    e_internal = np.asarray(v_pos) + 1j * x_transient_pu * np.asarray(i_plant_pos)
    return np.unwrap(np.angle(e_internal), axis=-1)


def classical_speed_pu(delta_rad: np.ndarray, dt_s: float, f0_hz: float) -> np.ndarray:
    """ω(t) of eq. 1.2 in per unit; the first sample has no predecessor and repeats the second."""
    delta_rad = np.asarray(delta_rad, dtype=np.float64)
    omega = np.empty_like(delta_rad)
    omega[..., 1:] = 1.0 + np.diff(delta_rad, axis=-1) / (2.0 * np.pi * f0_hz * dt_s)
    omega[..., 0] = omega[..., 1] if delta_rad.shape[-1] > 1 else 1.0
    return omega
