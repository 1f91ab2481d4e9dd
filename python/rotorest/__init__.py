"""rotorest: rotor angle and speed of power-plant generators from PMU phasors.

The heavy lifting (EMT simulation, phasor estimation, inference) is Rust, compiled into
``rotorest._rotorest``; this package is the thin, readable Python layer over it, plus the PyTorch
training code. Simulating, reading a dataset and building its tables need numpy alone; PyTorch
(the ``train`` extra, ``pip install 'rotorest[train]'``) is imported only by the parts that need
it (``RotorMLP``, ``export``, ``load``, training), so ``import rotorest`` stays light.

>>> import rotorest
>>> rotorest.MLP_FORMAT, rotorest.MLP_FORMAT_VERSION
('rotorest-mlp', '2')
"""

from typing import Any

from rotorest._rotorest import (
    MLP_FORMAT,
    MLP_FORMAT_VERSION,
    Estimate,
    Estimator,
    Pmu,
    __version__,
    case_toml,
    cases,
    load_flow,
    merge,
    sweep,
)
from rotorest.dataset import Dataset
from rotorest.distributed import ClusterProgress, ShardFailed, sweep_distributed
from rotorest.layout import input_names
from rotorest.noise import add_pmu_noise
from rotorest.simulation import PlantEquivalent, Simulation, Table, cct, plant, simulate

__all__ = [
    "MLP_FORMAT",
    "MLP_FORMAT_VERSION",
    "ClusterProgress",
    "Dataset",
    "Estimate",
    "Estimator",
    "PlantEquivalent",
    "Pmu",
    "RotorMLP",
    "ShardFailed",
    "Simulation",
    "Table",
    "__version__",
    "add_pmu_noise",
    "case_toml",
    "cases",
    "cct",
    "export",
    "input_names",
    "load",
    "load_flow",
    "merge",
    "plant",
    "simulate",
    "sweep",
    "sweep_distributed",
]

# Names served lazily because their modules import torch.
_LAZY = {
    "RotorMLP": "rotorest.mlp",
    "export": "rotorest.export",
    "load": "rotorest.export",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'rotorest' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(module), name)
