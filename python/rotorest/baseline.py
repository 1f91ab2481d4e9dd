"""The classical-model baseline (eq. 1.1-1.2): kept at its old name, now
:mod:`rotorest.baselines.classical` (the Kalman estimators are beside it in
:mod:`rotorest.baselines.kalman`)."""

from rotorest.baselines.classical import (
    classical_rotor_angle_rad,
    classical_speed_pu,
    positive_sequence,
)

__all__ = ["classical_rotor_angle_rad", "classical_speed_pu", "positive_sequence"]
