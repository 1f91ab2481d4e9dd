"""Kalman-filter dynamic state estimators (EKF, UKF) of the plant's rotor angle and speed.

The model-based alternative to the nets (Ghahremani & Kamwa, IEEE Trans. Energy Conversion,
2011; Zhou, Meng, Huang & Zhou, IEEE Trans. Smart Grid, 2015): the machine's own equations
run forward from one report to the next, and each report's current corrects them.

**Models.** Stator transients and ω's effect on the stator voltages neglected, no saturation
(Sauer & Pai, *Power System Dynamics and Stability*, 1998, ch. 6-7; Kundur, *Power System
Stability and Control*, 1994, ch. 5):

- *two-axis* (4th order, Sauer & Pai's two-axis model), states δ, ω, E'q, E'd::

      dδ/dt        = ω0·(ω - 1)
      2H dω/dt     = Pm - Te - D·(ω - 1)
      T'do dE'q/dt = -E'q - (Xd - X'd)·Id + Efd
      T'qo dE'd/dt = -E'd + (Xq - X'q)·Iq
      0 = E'd - Vd - Ra·Id + X'q·Iq,     0 = E'q - Vq - Ra·Iq - X'd·Id
      Te = E'd·Id + E'q·Iq + (X'q - X'd)·Id·Iq

- *subtransient* (6th order, the Anderson-Fouad model in its usual simplified form), states
  δ, ω, E'q, E'd, E''q, E''d: the E' equations as above, and::

      T''do dE''q/dt = E'q - E''q - (X'd - X''d)·Id
      T''qo dE''d/dt = E'd - E''d + (X'q - X''q)·Iq
      0 = E''d - Vd - Ra·Id + X''q·Iq,   0 = E''q - Vq - Ra·Iq - X''d·Id
      Te = E''d·Id + E''q·Iq + (X''q - X''d)·Id·Iq

with ``(Vd + jVq)·e^{j(δ - π/2)} = V`` (the q axis at δ in the synchronous frame, the d axis 90°
behind: docs/conventions.md), likewise for I. A machine with no q-axis transient circuit (a
salient-pole unit, ``t_qo_p_s`` absent: mis-reduced) has X'q = Xq and E'd ≡ 0: the two-axis
model is then the one-axis (3rd-order) model δ, ω, E'q, and the subtransient one has
``T''qo dE''d/dt = -E''d + (Xq - X''q)·Iq`` (5 states). The exciter and the governor are not
modelled: **Efd and Pm are constant inputs**, the values of the steady state the first report
shows (the PMU reports from t = 0, before the fault; one noisy report gives them with its noise),
and what the controls do after the fault is left to the process noise.

**Where the model meets the PMU.** The PMU measures the voltage of the HV bus and the currents
leaving it, whose sum is the plant's output (``docs/dataset.md``). The step-up transformer is a
lossless series reactance x_T between the machine and that bus, and adding a series reactance to
the stator equations above is the same as adding it to each of Xd, Xq, X'd, X'q, X''d, X''q (Te
and the EMF equations keep only their differences): the filter runs that *augmented* machine on
the PMU bus's voltage, with no terminal voltage to reconstruct. The transformer's vector group
puts the machine side ``30°·clock`` behind the HV side (YNd1: 30°); rotating the PMU's phasors
by it puts δ in the machine's own synchronous frame, the frame of the dataset's ``delta_*_rad``
(docs/conventions.md), with no offset fitted (the first report's δ matches the truth to 1e-4°
on kundur-omib). A plant of several units (mis-reduced: five alike units behind five alike
transformers) is one equivalent machine: rating ΣS, per-unit reactances, time constants and H of
its units, transformers in parallel (exact for alike units with equal dispatch, whose δ are then
equal, and each the centre of inertia's); its δ and ω estimate the plant's centre of inertia
(``delta_coi_rad``, ``omega_coi_pu``). Unlike units are refused.

**Formulation** (as Ghahremani & Kamwa 2011): the positive-sequence bus voltage is the model's
*input* (linear in time between reports), the plant's positive-sequence current the
*measurement* (real and imaginary parts, on the machine base). The transition is ``RK4_STEPS``
classical RK4 steps per report; the EKF linearises it and the measurement by central
differences, the UKF propagates a symmetric set of 2n sigma points (alpha = 1, κ = 0, β = 0: every
point weighted 1/2n; Julier & Uhlmann, Proc. IEEE 92(3), 2004), redrawn before the update.

**Noise, from the PMU error model, not tuned on any data** (:class:`PmuNoise`,
:func:`process_noise`):

- measurement R: the reports' additive uniform noise (a half-width on magnitudes, b on angles,
  ``[pmu.noise]`` / :func:`rotorest.add_pmu_noise`) gives each phase's phasor a radial variance
  a²/3 and a tangential variance |X|²·b²/3; the positive sequence averages three phases
  (variance / 3). On top, C37.118.1's steady-state limit TVE ≤ 1 % is taken as an error spread
  uniformly over the disc of radius 1 % · |X| (variance r²/4 per component), for every signal.
  The voltage's error enters through the input: R = R_I + J_V·R_V·J_Vᵀ with J_V = ∂I/∂V of the
  stator equations;
- process Q, per report interval Δt, from what the model leaves out: Efd may move by its own
  steady value within a report (an exciter at ceiling during a fault: sd(E'q) = Efd0·Δt/T'do,
  and the same sd for the subtransient EMFs, which follow); the accelerating power may be wrong by
  5 % of rating (stator DC offset, governor: sd(ω) = 0.05·Δt/2H, sd(δ) = ω0·sd(ω)·Δt/2); E'd by
  the q circuit's steady value (sd(E'd) = (Xq - X'q)·|I0|·Δt/T'qo).
- A report the model cannot explain — the PMU's window straddling a fault's inception or
  clearing, where C37.118.1 bounds only the response time, not the TVE — has a normalised
  innovation squared far above χ²(2); when it exceeds the 0.1 % point (``NIS_GATE``), R is scaled
  by NIS / gate for that report (a Huber-like weight), so the report still counts but cannot
  throw the state across the δ-E' ambiguity (V and I fix E' - V, not how δ and the EMFs' own
  angle share it).

The initial state is the steady state of the first report, with P0 = diag(0.05 rad, 1e-3 pu,
0.05 pu on each EMF)². A run **diverges** if a state or covariance becomes non-finite or the
angle error exceeds 90° (``divergence_deg``) at a report; from there it holds the last good
state.
"""

from __future__ import annotations

import math
import os
import re
import time
import tomllib
from dataclasses import dataclass
from typing import Any

import numpy as np

#: C37.118.1-2011 steady-state compliance limit on the total vector error.
TVE_LIMIT = 0.01
#: Accelerating power the model may get wrong, pu of rating (see the module docstring).
POWER_ERROR_PU = 0.05
#: χ²(2) at 0.1 %: a report whose NIS exceeds it has its R scaled by NIS / gate (module docstring).
NIS_GATE = 13.8155
#: Substeps of RK4 per report interval.
RK4_STEPS = 2


@dataclass(frozen=True)
class TwoAxisMachine:
    """One (equivalent) machine as the filters see it from the PMU bus, pu on its own base.

    The reactances already include the step-up transformer's ``x_t_pu`` (module docstring).
    ``tq0_p_s`` is ``None`` for a machine with no q-axis transient circuit (one-axis model).
    ``subtransient``: also the two subtransient EMFs (the 6th-order model, module docstring).
    ``phase_shift_rad``: how far the machine side lags the PMU bus (transformer vector group).
    ``current_scale``: multiplies a PMU current (pu of the system base) into the machine base.
    """

    xd_pu: float
    xq_pu: float
    xd_p_pu: float
    xq_p_pu: float
    ra_pu: float
    td0_p_s: float
    tq0_p_s: float | None
    h_s: float
    d_pu: float
    f0_hz: float
    xd_pp_pu: float = math.nan
    xq_pp_pu: float = math.nan
    td0_pp_s: float = math.nan
    tq0_pp_s: float = math.nan
    subtransient: bool = False
    x_t_pu: float = 0.0
    phase_shift_rad: float = 0.0
    current_scale: float = 1.0
    s_mva: float = 1.0

    @property
    def state_names(self) -> list[str]:
        names = ["delta_rad", "omega_pu", "eq_p_pu"]
        if self.tq0_p_s is not None:
            names.append("ed_p_pu")
        if self.subtransient:
            names += ["eq_pp_pu", "ed_pp_pu"]
        return names

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def omega0_rad_s(self) -> float:
        return 2.0 * math.pi * self.f0_hz

    def _emf(self, x: np.ndarray) -> tuple[Any, Any, float, float]:
        """(E_d, E_q, X_d, X_q) behind which the stator sits: E'', X'' (subtransient model) or
        E', X' (two-axis; E'd = 0 with no q transient circuit)."""
        if self.subtransient:
            return x[-1], x[-2], self.xd_pp_pu, self.xq_pp_pu
        ed = x[3] if self.tq0_p_s is not None else 0.0
        return ed, x[2], self.xd_p_pu, self.xq_p_pu

    # -- the stator ------------------------------------------------------------------------

    def _park(self, delta: np.ndarray, phasor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(d, q) parts of a phasor: ``(d + jq) = X·e^{-j(δ - π/2)}``."""
        dq = phasor * np.exp(-1j * (delta - 0.5 * math.pi))
        return dq.real, dq.imag

    def stator_currents(
        self, x: np.ndarray, v: np.ndarray | complex
    ) -> tuple[np.ndarray, np.ndarray]:
        """(Id, Iq) of states ``x`` (shape (n,) or (n, m)) at bus voltage ``v``: the two
        stator equations of the module docstring solved for the currents."""
        ed, eq, xd, xq = self._emf(x)
        vd, vq = self._park(x[0], v)
        ad, aq = ed - vd, eq - vq
        det = self.ra_pu**2 + xq * xd
        i_d = (self.ra_pu * ad + xq * aq) / det
        i_q = (self.ra_pu * aq - xd * ad) / det
        return i_d, i_q

    def current(self, x: np.ndarray, v: np.ndarray | complex) -> np.ndarray:
        """The measurement: [Re I, Im I] of the machine's current (pu, machine base)."""
        i_d, i_q = self.stator_currents(x, v)
        i = (i_d + 1j * i_q) * np.exp(1j * (x[0] - 0.5 * math.pi))
        return np.stack([i.real, i.imag])

    def derivatives(
        self, x: np.ndarray, v: np.ndarray | complex, efd_pu: float, pm_pu: float
    ) -> np.ndarray:
        """dx/dt of the model (module docstring) at bus voltage ``v``."""
        i_d, i_q = self.stator_currents(x, v)
        ed_s, eq_s, xd_s, xq_s = self._emf(x)
        te = ed_s * i_d + eq_s * i_q + (xq_s - xd_s) * i_d * i_q
        omega, eq = x[1], x[2]
        rows = [
            self.omega0_rad_s * (omega - 1.0),
            (pm_pu - te - self.d_pu * (omega - 1.0)) / (2.0 * self.h_s),
            (efd_pu - eq - (self.xd_pu - self.xd_p_pu) * i_d) / self.td0_p_s,
        ]
        if self.tq0_p_s is not None:
            ed = x[3]
            rows.append((-ed + (self.xq_pu - self.xq_p_pu) * i_q) / self.tq0_p_s)
        if self.subtransient:
            rows.append((eq - eq_s - (self.xd_p_pu - self.xd_pp_pu) * i_d) / self.td0_pp_s)
            if self.tq0_p_s is not None:
                d_ed = x[3] - ed_s + (self.xq_p_pu - self.xq_pp_pu) * i_q
            else:
                d_ed = -ed_s + (self.xq_pu - self.xq_pp_pu) * i_q
            rows.append(d_ed / self.tq0_pp_s)
        return np.stack(rows)

    def steady_state(self, v: complex, i: complex) -> tuple[np.ndarray, float, float]:
        """(x0, Efd, Pm) of the steady state with bus voltage ``v`` and current ``i`` (machine
        base and frame): E_Q = V + (Ra + jXq)·I lies on the q axis (the usual
        initialisation)."""
        delta = float(np.angle(v + (self.ra_pu + 1j * self.xq_pu) * i))
        _vd, vq = self._park(np.float64(delta), np.complex128(v))
        i_d, i_q = self._park(np.float64(delta), np.complex128(i))
        eq = vq + self.ra_pu * i_q + self.xd_p_pu * i_d
        efd = eq + (self.xd_pu - self.xd_p_pu) * i_d
        x0 = [delta, 1.0, eq]
        if self.tq0_p_s is not None:
            x0.append((self.xq_pu - self.xq_p_pu) * i_q)
        if self.subtransient:
            x0 += [vq + self.ra_pu * i_q + self.xd_pp_pu * i_d, (self.xq_pu - self.xq_pp_pu) * i_q]
        x = np.array(x0, dtype=np.float64)
        ed_s, eq_s, xd_s, xq_s = self._emf(x)
        te = ed_s * i_d + eq_s * i_q + (xq_s - xd_s) * i_d * i_q
        return x, float(efd), float(te)

    def transition(
        self,
        x: np.ndarray,
        v_from: complex,
        v_to: complex,
        dt_s: float,
        efd_pu: float,
        pm_pu: float,
        steps: int = RK4_STEPS,
    ) -> np.ndarray:
        """States after ``dt_s``: classical RK4 in ``steps`` substeps, the bus voltage linear in
        time from ``v_from`` to ``v_to``. ``x`` may be (n,) or a batch (n, m)."""
        h = dt_s / steps
        for k in range(steps):
            va = v_from + (v_to - v_from) * (k / steps)
            vm = v_from + (v_to - v_from) * ((k + 0.5) / steps)
            vb = v_from + (v_to - v_from) * ((k + 1) / steps)
            k1 = self.derivatives(x, va, efd_pu, pm_pu)
            k2 = self.derivatives(x + 0.5 * h * k1, vm, efd_pu, pm_pu)
            k3 = self.derivatives(x + 0.5 * h * k2, vm, efd_pu, pm_pu)
            k4 = self.derivatives(x + h * k3, vb, efd_pu, pm_pu)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    # -- from the PMU ----------------------------------------------------------------------

    def from_pmu(self, v_pos: np.ndarray, i_pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The PMU's positive-sequence bus voltage and plant current (pu of the system base,
        PMU frame) in the machine's frame and base."""
        turn = np.exp(-1j * self.phase_shift_rad)
        return np.asarray(v_pos) * turn, np.asarray(i_pos) * turn * self.current_scale


# ---------------------------------------------------------------------------------------------
# The plant of a case as one machine.


def _vector_group_shift_rad(group: str) -> float:
    """How far the LV side lags the HV side for a vector group such as ``YNd1`` (clock x 30°)."""
    m = re.search(r"(\d+)$", group)
    if m is None:
        raise ValueError(f"vector group '{group}' has no clock number")
    return math.radians(30.0 * int(m.group(1)))


def _case_text(case: str | os.PathLike[str]) -> str:
    from rotorest import _rotorest

    path = os.fspath(case)
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            return f.read()
    return _rotorest.case_toml(path)


def plant_machine(case: str | os.PathLike[str], subtransient: bool = False) -> TwoAxisMachine:
    """The plant of ``case`` (built-in name or TOML path) as one two-axis machine on the PMU
    bus (module docstring). ``ValueError`` naming the unit when a unit's data cannot be read
    into the model or the units are not alike (an equivalent of unlike units is not one
    machine)."""
    from rotorest import simulation

    doc = tomllib.loads(_case_text(case))
    eq = simulation.plant(case)
    f0 = float(doc["case"]["f_hz"])
    machines = {m["name"]: m for m in doc.get("machine", [])}
    transformers = {t["name"]: t for t in doc.get("transformer", [])}
    datas, shifts, y_t = [], [], 0.0
    for unit in eq.units:
        name = unit["machine"]
        try:
            data = doc["machine_data"][machines[name]["data"]]
        except KeyError as e:
            raise ValueError(f"plant unit '{name}': no machine data ({e})") from None
        datas.append(data)
        if unit["transformer"] is None:
            shifts.append(0.0)
            y_t = math.inf
        else:
            shifts.append(
                _vector_group_shift_rad(transformers[unit["transformer"]]["vector_group"])
            )
            y_t += 1.0 / float(unit["transformer_x_pu"])
    keys = (
        *("xd_pu", "xq_pu", "xd_p_pu", "xq_p_pu", "xd_pp_pu", "xq_pp_pu", "ra_pu"),
        *("t_do_p_s", "t_qo_p_s", "t_do_pp_s", "t_qo_pp_s", "h_s", "d_pu"),
    )
    first = datas[0]
    for unit, data, shift in zip(eq.units, datas, shifts, strict=True):
        if any(data.get(k) != first.get(k) for k in keys) or shift != shifts[0]:
            raise ValueError(
                f"plant unit '{unit['machine']}' is not like '{eq.units[0]['machine']}': "
                "one equivalent machine needs alike units"
            )
    s_mva = sum(float(d["s_mva"]) for d in datas)
    x_t_sys = 0.0 if math.isinf(y_t) else 1.0 / y_t
    x_t = x_t_sys * s_mva / eq.s_base_mva
    xq = float(first["xq_pu"])
    tq0 = first.get("t_qo_p_s")
    xq_p = float(first["xq_p_pu"]) if tq0 is not None else xq
    return TwoAxisMachine(
        xd_pu=float(first["xd_pu"]) + x_t,
        xq_pu=xq + x_t,
        xd_p_pu=float(first["xd_p_pu"]) + x_t,
        xq_p_pu=xq_p + x_t,
        ra_pu=float(first.get("ra_pu", 0.0)),
        td0_p_s=float(first["t_do_p_s"]),
        tq0_p_s=None if tq0 is None else float(tq0),
        h_s=float(first["h_s"]),
        d_pu=float(first.get("d_pu", 0.0)),
        f0_hz=f0,
        xd_pp_pu=float(first["xd_pp_pu"]) + x_t,
        xq_pp_pu=float(first["xq_pp_pu"]) + x_t,
        td0_pp_s=float(first["t_do_pp_s"]),
        tq0_pp_s=float(first["t_qo_pp_s"]),
        subtransient=subtransient,
        x_t_pu=x_t,
        phase_shift_rad=shifts[0],
        current_scale=eq.s_base_mva / s_mva,
        s_mva=s_mva,
    )


# ---------------------------------------------------------------------------------------------
# Noise.


@dataclass(frozen=True)
class PmuNoise:
    """The PMU's report errors: uniform half-widths on magnitudes (pu) and angles (rad), as
    ``[pmu.noise]`` and :func:`rotorest.add_pmu_noise` add them, and the TVE floor."""

    magnitude_uniform_pu: float = 0.0
    angle_uniform_rad: float = 0.0
    tve: float = TVE_LIMIT

    def positive_sequence_variance(self, magnitude: np.ndarray) -> np.ndarray:
        """Variance per rectangular component of a positive-sequence phasor whose phases
        have magnitude ``magnitude``: uniform noise (averaged over three phases) plus the TVE
        floor (module docstring). Isotropic: radial and tangential parts averaged."""
        mag = np.asarray(magnitude, dtype=np.float64)
        radial = self.magnitude_uniform_pu**2 / 3.0
        tangential = mag**2 * self.angle_uniform_rad**2 / 3.0
        uniform = (radial + tangential) / 2.0 / 3.0
        return uniform + (self.tve * mag) ** 2 / 4.0


def process_noise(
    machine: TwoAxisMachine, x0: np.ndarray, efd_pu: float, i0_pu: float, dt_s: float
) -> np.ndarray:
    """Q per report interval, from what the model leaves out (module docstring)."""
    s_omega = POWER_ERROR_PU * dt_s / (2.0 * machine.h_s)
    sig = [
        machine.omega0_rad_s * s_omega * dt_s / 2.0,
        s_omega,
        abs(efd_pu) * dt_s / machine.td0_p_s,
    ]
    if machine.tq0_p_s is not None:
        sig.append((machine.xq_pu - machine.xq_p_pu) * i0_pu * dt_s / machine.tq0_p_s)
    if machine.subtransient:
        # E''q and E''d follow the transient EMFs within T''o: the unmodelled field voltage
        # reaches them through E'q, so they get E'q's sd.
        sig += [sig[2], sig[2]]
    return np.diag(np.square(sig))


def initial_sigma(machine: TwoAxisMachine) -> np.ndarray:
    """sd of P0: 0.05 rad, 1e-3 pu, 0.05 pu on every EMF."""
    return np.array([0.05, 1e-3] + [0.05] * (machine.n_states - 2))


# ---------------------------------------------------------------------------------------------
# The filters.


@dataclass
class FilterRun:
    """A filter over one scenario: states (reports, n), their covariance (reports, n, n), NIS
    per report, whether it diverged (and at which report), and the mean cost of one report
    (µs)."""

    state_names: list[str]
    x: np.ndarray
    p: np.ndarray
    nis: np.ndarray
    diverged_at: int | None
    us_per_report: float

    @property
    def sigma(self) -> np.ndarray:
        """sd of each state at each report (reports, n)."""
        return np.sqrt(np.clip(np.diagonal(self.p, axis1=1, axis2=2), 0.0, None))

    @property
    def delta_rad(self) -> np.ndarray:
        return self.x[:, 0]

    @property
    def omega_pu(self) -> np.ndarray:
        return self.x[:, 1]


class _Filter:
    """What the EKF and UKF share: the model, its inputs, the noise and the run loop."""

    kind = ""

    def __init__(
        self,
        machine: TwoAxisMachine,
        dt_s: float,
        noise: PmuNoise | None = None,
        q_scale: float = 1.0,
    ) -> None:
        self.m = machine
        self.dt_s = float(dt_s)
        self.noise = noise or PmuNoise()
        self.q_scale = float(q_scale)

    def measurement_noise(
        self, x: np.ndarray, v: complex, v_mag: float, i_mags: np.ndarray
    ) -> np.ndarray:
        """R of the current at state ``x``: the current signals' own noise (on the machine
        base) plus the bus voltage's, carried through ∂I/∂V of the stator equations."""
        r_i = float(np.sum(self.noise.positive_sequence_variance(i_mags))) * self.m.current_scale**2
        r_v = float(self.noise.positive_sequence_variance(v_mag))
        eps = 1e-6
        i0 = self.m.current(x, v)
        jv = np.stack(
            [(self.m.current(x, v + eps) - i0) / eps, (self.m.current(x, v + 1j * eps) - i0) / eps],
            axis=1,
        )
        return r_i * np.eye(2) + r_v * (jv @ jv.T)

    def run(
        self,
        v_pos: np.ndarray,
        i_pos: np.ndarray,
        v_mag: np.ndarray | None = None,
        i_mags: np.ndarray | None = None,
        x_initial: np.ndarray | None = None,
        p_initial: np.ndarray | None = None,
        inputs: tuple[float, float] | None = None,
        truth_delta_rad: np.ndarray | None = None,
        divergence_deg: float = 90.0,
    ) -> FilterRun:
        """Runs over one scenario's reports. ``v_pos``, ``i_pos``: positive-sequence bus
        voltage and plant current (machine frame and base, :meth:`TwoAxisMachine.from_pmu`).
        ``v_mag`` (reports,) and ``i_mags`` (reports, signals): the per-signal magnitudes (pu
        of the system base) the noise model scales with; default |v_pos| and |i_pos| on the
        system base. The first report fixes Efd and Pm (and the state, unless ``x_initial``;
        P0 is :func:`initial_sigma` squared unless ``p_initial``; ``inputs`` = (Efd, Pm)
        replaces the first report's).
        ``truth_delta_rad`` lets the run flag an angle error above ``divergence_deg``."""
        v_pos, i_pos = np.asarray(v_pos), np.asarray(i_pos)
        n_rep = len(v_pos)
        if n_rep == 0 or len(i_pos) != n_rep:
            raise ValueError(f"{self.kind}: {n_rep} voltages and {len(i_pos)} currents")
        if v_mag is None:
            v_mag = np.abs(v_pos)
        if i_mags is None:
            i_mags = (np.abs(i_pos) / self.m.current_scale)[:, None]
        x_ss, efd, pm = self.m.steady_state(complex(v_pos[0]), complex(i_pos[0]))
        if inputs is not None:
            efd, pm = (float(u) for u in inputs)
        x = x_ss.copy() if x_initial is None else np.asarray(x_initial, dtype=np.float64).copy()
        n = self.m.n_states
        p = np.diag(np.square(initial_sigma(self.m))) if p_initial is None else np.array(p_initial)
        q = self.q_scale * process_noise(self.m, x_ss, efd, float(abs(i_pos[0])), self.dt_s)
        xs, ps, nis = np.empty((n_rep, n)), np.empty((n_rep, n, n)), np.full(n_rep, np.nan)
        diverged_at: int | None = None
        t0 = time.perf_counter()
        for k in range(n_rep):
            if diverged_at is None:
                v_prev = v_pos[k - 1] if k > 0 else v_pos[0]
                r = self.measurement_noise(x, v_pos[k], float(v_mag[k]), np.atleast_1d(i_mags[k]))
                z = np.array([i_pos[k].real, i_pos[k].imag])
                try:
                    x_new, p_new, nis_k = self._step(
                        x, p, v_prev, v_pos[k], z, r, q, efd, pm, k == 0
                    )
                except np.linalg.LinAlgError:
                    x_new, p_new, nis_k = x, p * np.nan, np.nan
                bad = not (np.all(np.isfinite(x_new)) and np.all(np.isfinite(p_new)))
                if not bad and truth_delta_rad is not None:
                    err = (x_new[0] - truth_delta_rad[k] + math.pi) % (2 * math.pi) - math.pi
                    bad = abs(math.degrees(err)) > divergence_deg
                if bad:
                    diverged_at = k
                else:
                    x, p, nis[k] = x_new, p_new, nis_k
            xs[k] = x
            ps[k] = p
        us = (time.perf_counter() - t0) / n_rep * 1e6
        return FilterRun(self.m.state_names, xs, ps, nis, diverged_at, us)

    def _step(self, x, p, v_prev, v, z, r, q, efd, pm, first):  # pragma: no cover - abstract
        raise NotImplementedError


def _steps(n: int) -> np.ndarray:
    """Central-difference steps: 1e-6 on every state, 1e-7 on ω (pu)."""
    eps = np.full(n, 1e-6)
    eps[1] = 1e-7
    return eps


class ExtendedKalman(_Filter):
    """EKF: the transition and the measurement linearised by central differences."""

    kind = "ekf"

    def _step(self, x, p, v_prev, v, z, r, q, efd, pm, first):
        n = len(x)
        if not first:
            eps = _steps(n)
            batch = np.concatenate(
                [x[:, None], x[:, None] + np.diag(eps), x[:, None] - np.diag(eps)], axis=1
            )
            out = self.m.transition(batch, v_prev, v, self.dt_s, efd, pm)
            x = out[:, 0]
            f = (out[:, 1 : n + 1] - out[:, n + 1 :]) / (2.0 * eps)
            p = f @ p @ f.T + q
        eps = _steps(n)
        batch = np.concatenate([x[:, None] + np.diag(eps), x[:, None] - np.diag(eps)], axis=1)
        hz = self.m.current(batch, v)
        h = (hz[:, :n] - hz[:, n:]) / (2.0 * eps)
        y = z - self.m.current(x, v)
        s = h @ p @ h.T + r
        nis = float(y @ np.linalg.solve(s, y))
        if nis > NIS_GATE:
            r = r * (nis / NIS_GATE)
            s = h @ p @ h.T + r
        k_gain = np.linalg.solve(s, h @ p).T
        x = x + k_gain @ y
        i_kh = np.eye(n) - k_gain @ h
        p = i_kh @ p @ i_kh.T + k_gain @ r @ k_gain.T  # Joseph form: stays symmetric PSD
        return x, 0.5 * (p + p.T), nis


class UnscentedKalman(_Filter):
    """UKF: 2n symmetric sigma points (alpha = 1, κ = 0, β = 0), redrawn after the prediction."""

    kind = "ukf"

    @staticmethod
    def _sigma(x: np.ndarray, p: np.ndarray) -> np.ndarray:
        n = len(x)
        root = np.linalg.cholesky(n * p)
        return np.concatenate([x[:, None] + root, x[:, None] - root], axis=1)

    def _step(self, x, p, v_prev, v, z, r, q, efd, pm, first):
        n = len(x)
        if not first:
            pts = self.m.transition(self._sigma(x, p), v_prev, v, self.dt_s, efd, pm)
            x = pts.mean(axis=1)
            dx = pts - x[:, None]
            p = dx @ dx.T / (2 * n) + q
        pts = self._sigma(x, p)
        hz = self.m.current(pts, v)
        z_hat = hz.mean(axis=1)
        dz, dx = hz - z_hat[:, None], pts - x[:, None]
        pzz = dz @ dz.T / (2 * n)
        s = pzz + r
        y = z - z_hat
        nis = float(y @ np.linalg.solve(s, y))
        if nis > NIS_GATE:
            s = pzz + r * (nis / NIS_GATE)
        c = dx @ dz.T / (2 * n)
        k_gain = np.linalg.solve(s, c.T).T
        x = x + k_gain @ y
        p = p - k_gain @ s @ k_gain.T
        return x, 0.5 * (p + p.T), nis


FILTERS = {"ekf": ExtendedKalman, "ukf": UnscentedKalman}
