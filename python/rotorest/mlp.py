"""The thesis's MLPs in PyTorch, exactly as ``mlp-infer`` evaluates them (docs/model-format.md).

A :class:`RotorMLP` maps raw PMU quantities (the names of :data:`COLUMNS` at lags, e.g.
``"i_tl1_a_mag_pu@t-2"``, or of :data:`RECTANGULAR_COLUMNS`) to raw rotor-state outputs
(``sin_delta``, ``cos_delta``, ``omega_pu``, and ``…@t+1``): inputs are scaled from [min, max] to
[-1, 1], run through tanh hidden layers and a linear output layer, and scaled back, as the thesis
does with MATLAB's ``mapminmax``. Train on :meth:`RotorMLP.forward_scaled` (loss on scaled
targets, like the thesis's MSE figures) and export with :func:`rotorest.export.export`.

>>> import torch
>>> net = RotorMLP(input_names(lags=(0, 2)), ["omega_pu"], hidden=(10, 10))
>>> net.widths
[60, 10, 10, 1]
>>> x = torch.rand(5, 60)
>>> net.fit_scaling(x, torch.rand(5, 1))
>>> net(x).shape
torch.Size([5, 1])
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

SIGNALS = ("v_bus2000", "i_tl1", "i_tl2", "i_tl3", "i_load")
"""Measured signals of Table 5.12, in column order."""

COLUMNS: tuple[str, ...] = tuple(
    f"{signal}_{phase}_{part}"
    for signal in SIGNALS
    for phase in "abc"
    for part in ("mag_pu", "ang_rad")
)
"""The 30 quantities of one PMU report, in the order ``mlp-infer`` expects them."""

RECTANGULAR_COLUMNS: tuple[str, ...] = tuple(
    c.replace("_mag_pu", "_re_pu").replace("_ang_rad", "_im_pu") for c in COLUMNS
)
"""The same phasors in rectangular form, derived from one report: ``{s}_{p}_re_pu`` =
mag·cos(ang) and ``{s}_{p}_im_pu`` = mag·sin(ang). The classical model (eq. 1.1) is linear in
them, and they do not jump where an angle wraps at ±π, so small nets learn δ far better from them
(docs/model-format.md)."""

OUTPUTS = (
    "sin_delta",
    "cos_delta",
    "omega_pu",
    "sin_delta@t+1",
    "cos_delta@t+1",
    "omega_pu@t+1",
)
"""Output names a model may have."""

MAX_LAG = 99


def input_names(lags: Sequence[int] = (0, 2), columns: Sequence[str] = COLUMNS) -> list[str]:
    """Input names for ``columns`` at each lag, lag-major: the thesis's 60-input nets are
    ``input_names((0, 2))`` (all 30 columns at t, then all 30 at t-2)."""
    return [f"{c}@t" if lag == 0 else f"{c}@t-{lag}" for lag in lags for c in columns]


def rectangular(x: np.ndarray, names: Sequence[str]) -> tuple[np.ndarray, list[str]]:
    """Polar phasor inputs → rectangular: each ``{s}_{p}_mag_pu@lag`` and its
    ``{s}_{p}_ang_rad@lag`` (both needed) become ``…_re_pu@lag`` and ``…_im_pu@lag`` in the same
    two places; other columns pass through. ``x`` is (rows, inputs); a new array is returned."""
    names = list(names)
    index = {n: k for k, n in enumerate(names)}
    xa = np.asarray(x)
    out = xa.astype(np.promote_types(xa.dtype, np.float32), copy=True)
    new_names = list(names)
    for k, name in enumerate(names):
        base, sep, lag = name.partition("@")
        if not base.endswith("_mag_pu"):
            continue
        partner = f"{base.removesuffix('_mag_pu')}_ang_rad{sep}{lag}"
        if partner not in index:
            raise ValueError(f"input '{name}' has no angle '{partner}' to make it rectangular")
        j = index[partner]
        mag, ang = xa[:, k], xa[:, j]
        out[:, k], out[:, j] = mag * np.cos(ang), mag * np.sin(ang)
        new_names[k] = name.replace("_mag_pu@", "_re_pu@")
        new_names[j] = partner.replace("_ang_rad@", "_im_pu@")
    orphans = [n for n in new_names if "_ang_rad@" in n]
    if orphans:
        raise ValueError(f"angle inputs {orphans[:3]} have no magnitude to make them rectangular")
    return out, new_names


def parse_input(name: str) -> tuple[str, int]:
    """``"i_tl1_a_mag_pu@t-2"`` → ``("i_tl1_a_mag_pu", 2)``; ``ValueError`` if not valid."""
    base, sep, suffix = name.partition("@")
    if not sep or (base not in COLUMNS and base not in RECTANGULAR_COLUMNS):
        raise ValueError(f"input '{name}' is not COLUMN@t or COLUMN@t-k (k in 1..{MAX_LAG})")
    if suffix == "t":
        return base, 0
    digits = suffix[2:] if suffix.startswith("t-") else ""
    if not digits.isdigit() or digits.startswith("0") or not 1 <= int(digits) <= MAX_LAG:
        raise ValueError(f"input '{name}': lag must be written @t or @t-k with k in 1..{MAX_LAG}")
    return base, int(digits)


def canonical_output(name: str) -> str:
    """``"sin_delta@t"`` → ``"sin_delta"``; ``ValueError`` for unknown outputs."""
    name = name.removesuffix("@t")
    if name not in OUTPUTS:
        raise ValueError(f"output '{name}' is not one of {', '.join(OUTPUTS)}")
    return name


class RotorMLP(nn.Module):
    """An MLP with tanh hidden layers, a linear output layer and min/max scaling built in.

    ``inputs`` and ``outputs`` name the columns (see :func:`input_names`, :data:`OUTPUTS`);
    ``hidden`` the hidden widths (the thesis's "60-10-10" is ``hidden=(10, 10)`` with 60 inputs).
    Scaling defaults to [-1, 1] (identity) until :meth:`fit_scaling` or :meth:`set_scaling`.
    """

    def __init__(
        self,
        inputs: Sequence[str],
        outputs: Sequence[str],
        hidden: Sequence[int] = (10, 10),
        *,
        dtype: torch.dtype = torch.float32,
    ) -> None:
        super().__init__()
        for name in inputs:
            parse_input(name)
        self.inputs = list(inputs)
        self.outputs = [canonical_output(o) for o in outputs]
        if len(set(self.outputs)) != len(self.outputs):
            raise ValueError(f"outputs repeat a name: {self.outputs}")
        if not self.inputs or not self.outputs:
            raise ValueError("a net needs at least one input and one output")
        widths = [len(self.inputs), *map(int, hidden), len(self.outputs)]
        if any(w < 1 for w in widths):
            raise ValueError(f"layer widths must be positive, got {widths}")
        self.layers = nn.ModuleList(
            nn.Linear(a, b, dtype=dtype) for a, b in itertools.pairwise(widths)
        )
        n_in, n_out = widths[0], widths[-1]
        self.register_buffer("input_min", -torch.ones(n_in, dtype=dtype))
        self.register_buffer("input_max", torch.ones(n_in, dtype=dtype))
        self.register_buffer("output_min", -torch.ones(n_out, dtype=dtype))
        self.register_buffer("output_max", torch.ones(n_out, dtype=dtype))

    @property
    def widths(self) -> list[int]:
        """Layer widths, input first (``[60, 10, 10, 1]``)."""
        return [self.layers[0].in_features, *(layer.out_features for layer in self.layers)]

    def set_scaling(
        self,
        input_min: torch.Tensor,
        input_max: torch.Tensor,
        output_min: torch.Tensor,
        output_max: torch.Tensor,
    ) -> None:
        """Sets the raw-unit ranges mapped to [-1, 1]; ``ValueError`` if any max < min."""
        for name, lo, hi in (
            ("input", input_min, input_max),
            ("output", output_min, output_max),
        ):
            if torch.any(hi < lo) or not torch.all(torch.isfinite(lo) & torch.isfinite(hi)):
                raise ValueError(f"{name} ranges must be finite with max >= min")
        dtype = self.input_min.dtype
        self.input_min.copy_(torch.as_tensor(input_min, dtype=dtype))
        self.input_max.copy_(torch.as_tensor(input_max, dtype=dtype))
        self.output_min.copy_(torch.as_tensor(output_min, dtype=dtype))
        self.output_max.copy_(torch.as_tensor(output_max, dtype=dtype))

    def fit_scaling(self, x: torch.Tensor, y: torch.Tensor) -> None:
        """Ranges from training data: per column min and max of raw ``x`` (n, inputs) and ``y``
        (n, outputs), as ``mapminmax`` does."""
        self.set_scaling(x.amin(0), x.amax(0), y.amin(0), y.amax(0))

    def _input_gain(self) -> torch.Tensor:
        span = self.input_max - self.input_min
        return torch.where(span > 0, 2 / span, torch.zeros_like(span))

    def scale_inputs(self, x: torch.Tensor) -> torch.Tensor:
        """Raw inputs → [-1, 1] (a constant column maps to -1)."""
        return (x - self.input_min) * self._input_gain() - 1

    def scale_outputs(self, y: torch.Tensor) -> torch.Tensor:
        """Raw targets → [-1, 1], the space the loss is computed in."""
        span = self.output_max - self.output_min
        gain = torch.where(span > 0, 2 / span, torch.zeros_like(span))
        return (y - self.output_min) * gain - 1

    def unscale_outputs(self, y_s: torch.Tensor) -> torch.Tensor:
        """[-1, 1] → raw outputs."""
        return (y_s + 1) * ((self.output_max - self.output_min) / 2) + self.output_min

    def forward_scaled(self, x_s: torch.Tensor) -> torch.Tensor:
        """Scaled inputs → scaled outputs (train on this)."""
        h = x_s
        for layer in self.layers[:-1]:
            h = torch.tanh(layer(h))
        return self.layers[-1](h)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Raw inputs (n, inputs) → raw outputs (n, outputs), what ``mlp-infer`` computes."""
        return self.unscale_outputs(self.forward_scaled(self.scale_inputs(x)))

    def extra_repr(self) -> str:
        return f"widths={self.widths}, outputs={self.outputs}"
