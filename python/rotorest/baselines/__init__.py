"""Baselines beside the nets, from the same PMU phasors.

- :mod:`~rotorest.baselines.classical`: the thesis's classical model (eq. 1.1-1.2), also
  importable as :mod:`rotorest.baseline`;
- :mod:`~rotorest.baselines.kalman`: EKF and UKF dynamic state estimators on the plant's
  two-axis machine model.
"""

from rotorest.baselines.classical import (
    classical_rotor_angle_rad,
    classical_speed_pu,
    positive_sequence,
)
from rotorest.baselines.kalman import (
    ExtendedKalman,
    FilterRun,
    PmuNoise,
    TwoAxisMachine,
    UnscentedKalman,
    plant_machine,
)

__all__ = [
    "ExtendedKalman",
    "FilterRun",
    "PmuNoise",
    "TwoAxisMachine",
    "UnscentedKalman",
    "classical_rotor_angle_rad",
    "classical_speed_pu",
    "plant_machine",
    "positive_sequence",
]
