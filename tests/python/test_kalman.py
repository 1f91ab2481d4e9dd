"""The Kalman dynamic state estimators (rotorest.baselines.kalman) against references that are
not our code:

- trajectories of the machine equations written out here from Sauer & Pai (1998, the two-axis
  model) and Anderson & Fouad (the 6th-order model) and integrated by scipy's RK45 (an independent
  integrator and an independent transcription of the equations): from a wrong initial guess
  the filters converge to the true states;
- the χ² distribution (scipy.stats): on a linear(ised) case with Gaussian noise drawn from the
  filters' own Q and R, NEES and NIS over Monte-Carlo runs lie in their χ² bounds
  (Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to Tracking*, §5.4);
- the EMT simulator's truth (``rotorgen sweep`` on a tiny kundur-omib grid): δ within a bound,
  no run diverges.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

scipy_integrate = pytest.importorskip("scipy.integrate")
scipy_stats = pytest.importorskip("scipy.stats")

from rotorest import baseline, baselines  # noqa: E402
from rotorest.baselines import kalman  # noqa: E402
from rotorest.experiments import kalman as kalman_eval  # noqa: E402

F0_HZ = 60.0
W0 = 2.0 * math.pi * F0_HZ
DT_S = 1.0 / 60.0
# Kundur Example 13.2's machine (Table 4.1 of the thesis), its step-up transformer j0.15 added
# to every reactance, behind an external j0.5 to an infinite bus.
X_T, X_E, E_B = 0.15, 0.5, 0.90081
KUNDUR = dict(
    xd=1.81,
    xq=1.76,
    xd_p=0.30,
    xq_p=0.65,
    xd_pp=0.23,
    xq_pp=0.25,
    ra=0.003,
    td0_p=8.0,
    tq0_p=1.0,
    td0_pp=0.030,
    tq0_pp=0.070,
    h=3.5,
    d=0.0,
)


def machine(subtransient: bool) -> kalman.TwoAxisMachine:
    k = KUNDUR
    return kalman.TwoAxisMachine(
        xd_pu=k["xd"] + X_T,
        xq_pu=k["xq"] + X_T,
        xd_p_pu=k["xd_p"] + X_T,
        xq_p_pu=k["xq_p"] + X_T,
        ra_pu=k["ra"],
        td0_p_s=k["td0_p"],
        tq0_p_s=k["tq0_p"],
        h_s=k["h"],
        d_pu=k["d"],
        f0_hz=F0_HZ,
        xd_pp_pu=k["xd_pp"] + X_T,
        xq_pp_pu=k["xq_pp"] + X_T,
        td0_pp_s=k["td0_pp"],
        tq0_pp_s=k["tq0_pp"],
        subtransient=subtransient,
        x_t_pu=X_T,
    )


# ---------------------------------------------------------------------------------------------
# The reference: the machine on an infinite bus, written out here, integrated by scipy.


def _reference(subtransient: bool):
    """(rhs(xe, e_b, efd, pm), bus(x, xe, e_b) -> (V, I)) of the machine behind ``xe`` to an
    infinite bus ``e_b`` (complex), the PMU bus between the transformer and the line. Sauer &
    Pai's two-axis model and the Anderson-Fouad subtransient model, stator algebraic, no
    saturation."""
    k = KUNDUR
    xd_p, xq_p = k["xd_p"] + X_T, k["xq_p"] + X_T
    xd_pp, xq_pp = k["xd_pp"] + X_T, k["xq_pp"] + X_T

    def currents(x, xe, e_b):
        delta = x[0]
        ed_s, eq_s = (x[5], x[4]) if subtransient else (x[3], x[2])
        xd_s, xq_s = (xd_pp, xq_pp) if subtransient else (xd_p, xq_p)
        vb = e_b * np.exp(-1j * (delta - math.pi / 2))  # Vd + jVq of the infinite bus
        # Ed_s - vbd - ra Id + (Xq_s + xe) Iq = 0 ; Eq_s - vbq - ra Iq - (Xd_s + xe) Id = 0
        a = np.array([[k["ra"], -(xq_s + xe)], [xd_s + xe, k["ra"]]])
        i_d, i_q = np.linalg.solve(a, [ed_s - vb.real, eq_s - vb.imag])
        return i_d, i_q, ed_s, eq_s, xd_s, xq_s

    def rhs_with(xe, e_b, efd, pm):
        def rhs(_t, x):
            i_d, i_q, ed_s, eq_s, xd_s, xq_s = currents(x, xe, e_b)
            te = ed_s * i_d + eq_s * i_q + (xq_s - xd_s) * i_d * i_q
            dx = [
                W0 * (x[1] - 1.0),
                (pm - te - k["d"] * (x[1] - 1.0)) / (2 * k["h"]),
                (efd - x[2] - (k["xd"] + X_T - xd_p) * i_d) / k["td0_p"],
                (-x[3] + (k["xq"] + X_T - xq_p) * i_q) / k["tq0_p"],
            ]
            if subtransient:
                dx += [
                    (x[2] - x[4] - (xd_p - xd_pp) * i_d) / k["td0_pp"],
                    (x[3] - x[5] + (xq_p - xq_pp) * i_q) / k["tq0_pp"],
                ]
            return dx

        return rhs

    def bus(x, xe, e_b):
        i_d, i_q, *_ = currents(x, xe, e_b)
        i = (i_d + 1j * i_q) * np.exp(1j * (x[0] - math.pi / 2))
        return e_b + 1j * xe * i, i

    return rhs_with, bus


# The operating point: 0.9 + j0.3 pu leaving a PMU bus at 1.0 pu; the infinite bus is where
# the line puts it.
V0, I0 = 1.0 + 0.0j, 0.9 - 0.3j
E_B = V0 - 1j * X_E * I0


def _trajectory(subtransient: bool, t_end_s: float = 3.0):
    """True states and PMU-bus phasors at the reports: steady state, then the line's
    reactance steps from j0.5 to j1.0 between 0.1 s and 0.25 s (a parallel circuit out and
    back), solved by RK45 to rtol 1e-10 between the events."""
    rhs_with, bus = _reference(subtransient)
    x0, efd, pm = machine(subtransient).steady_state(V0, I0)
    assert np.max(np.abs(rhs_with(X_E, E_B, efd, pm)(0.0, x0))) < 1e-9
    times = np.arange(0.0, t_end_s + 1e-9, DT_S)
    segments = [(0.0, 0.1, X_E), (0.1, 0.25, 2 * X_E), (0.25, t_end_s + DT_S, X_E)]
    xs, state = [], x0
    for t_a, t_b, xe in segments:
        inside = times[(times >= t_a - 1e-12) & (times < t_b - 1e-12)]
        sol = scipy_integrate.solve_ivp(
            rhs_with(xe, E_B, efd, pm),
            (t_a, t_b),
            state,
            method="RK45",
            rtol=1e-10,
            atol=1e-12,
            t_eval=inside,
            dense_output=True,
        )
        xs += [(sol.y[:, j], xe) for j in range(sol.y.shape[1])]
        state = sol.sol(t_b)
    x_true = np.array([x for x, _ in xs])
    vi = [bus(x, xe, E_B) for x, xe in xs]
    return times, x_true, np.array([v for v, _ in vi]), np.array([i for _, i in vi])


@pytest.mark.parametrize("subtransient", [False, True], ids=["two-axis", "subtransient"])
@pytest.mark.parametrize("kind", ["ekf", "ukf"])
def test_filters_converge_to_an_independent_rk45_trajectory(kind, subtransient):
    """Noise-free reports of a scipy-RK45 trajectory (equations transcribed here), a wrong
    initial guess (δ +10°, ω +0.005 pu, E'q -0.05, E'd +0.05): the estimate converges to the
    true state. Slowly: V and I fix E' - V but not how δ and the EMFs' own angle share it, and
    that split is told apart only by the q circuit's relaxation (T'qo = 1 s), so the error
    decays over seconds (measured: 3° at 1 s, 0.4° at 3 s, < 0.02° at 6 s). The filter's only
    modelling error is the bus voltage taken linear between reports (0.15-0.56° at the
    reactance steps from the right initial state)."""
    m = machine(subtransient)
    _, x_true, v, i = _trajectory(subtransient, t_end_s=8.0)
    wrong = x_true[0].copy()
    wrong[:4] += [math.radians(10.0), 0.005, -0.05, 0.05]
    run = kalman.FILTERS[kind](m, DT_S).run(v, i, x_initial=wrong)
    assert run.diverged_at is None
    d_err = np.abs(np.degrees(run.delta_rad - x_true[:, 0]))
    w_err = np.abs(run.omega_pu - x_true[:, 1])
    at = {t: round(t / DT_S) for t in (1.0, 4.0, 6.0)}
    assert d_err[at[4.0]] < d_err[at[1.0]] / 5.0, d_err[[at[1.0], at[4.0]]]
    assert np.max(d_err[at[6.0] :]) < 0.05, np.max(d_err[at[6.0] :])
    assert np.max(w_err[at[4.0] :]) < 2e-5, np.max(w_err[at[4.0] :])
    assert np.max(np.abs(run.x[at[6.0] :, 2] - x_true[at[6.0] :, 2])) < 2e-3


def test_steady_state_is_the_reference_equilibrium():
    """The filter's steady state from (V, I) is a fixed point of the reference equations, and
    the reference's own bus phasors at it are (V, I) back."""
    for sub in (False, True):
        rhs_with, bus = _reference(sub)
        x0, efd, pm = machine(sub).steady_state(V0, I0)
        assert np.max(np.abs(rhs_with(X_E, E_B, efd, pm)(0.0, x0))) < 1e-9
        v, i = bus(x0, X_E, E_B)
        assert abs(v - V0) < 1e-12 and abs(i - I0) < 1e-12
        assert pm == pytest.approx((V0 * np.conj(I0)).real + KUNDUR["ra"] * abs(I0) ** 2)


# ---------------------------------------------------------------------------------------------
# Consistency: NEES and NIS against χ².


@pytest.mark.parametrize("kind", ["ekf", "ukf"])
def test_nees_and_nis_lie_in_their_chi2_bounds(kind):
    """Linear(ised) case: the machine at its equilibrium on a fixed bus voltage, true states
    driven by Gaussian noise of the filter's own Q, measurements with its own R, P0-drawn
    initial errors (small: the linear regime). Over 40 runs the average NEES (n dof) and NIS
    (2 dof) at each report lie in the two-sided 95 % χ² interval at least 85 % of the time
    (95 % expected; Bar-Shalom et al. §5.4.2)."""
    rng = np.random.default_rng(7)
    m = machine(False)
    v = 1.0 + 0.0j
    i = 0.8 - 0.3j
    x_ss, efd, pm = m.steady_state(v, i)
    n, runs, steps = m.n_states, 40, 60
    p0 = np.diag(np.square([1e-3, 1e-5, 1e-3, 1e-3]))
    flt = kalman.FILTERS[kind](m, DT_S, kalman.PmuNoise(magnitude_uniform_pu=0.002))
    q = kalman.process_noise(m, x_ss, efd, abs(i), DT_S)
    nees = np.empty((runs, steps))
    nis = np.empty((runs, steps))
    for r in range(runs):
        x = x_ss + rng.multivariate_normal(np.zeros(n), p0)
        z_all = np.empty(steps, dtype=complex)
        xs = np.empty((steps, n))
        for k in range(steps):
            if k:
                x = m.transition(x, v, v, DT_S, efd, pm) + rng.multivariate_normal(np.zeros(n), q)
            xs[k] = x
            rk = flt.measurement_noise(x, v, abs(v), np.array([abs(i)]))
            zk = m.current(x, v) + rng.multivariate_normal(np.zeros(2), rk)
            z_all[k] = zk[0] + 1j * zk[1]
        run = flt.run(np.full(steps, v), z_all, x_initial=x_ss, p_initial=p0, inputs=(efd, pm))
        err = run.x - xs
        nees[r] = np.einsum("ki,kij,kj->k", err, np.linalg.inv(run.p), err)
        nis[r] = run.nis
    lo_x, hi_x = scipy_stats.chi2.ppf([0.025, 0.975], runs * n) / runs
    lo_z, hi_z = scipy_stats.chi2.ppf([0.025, 0.975], runs * 2) / runs
    a_nis = nis[:, 1:].mean(axis=0)
    assert np.mean((a_nis > lo_z) & (a_nis < hi_z)) >= 0.85, a_nis
    a_nees = nees.mean(axis=0)
    assert np.mean((a_nees > lo_x) & (a_nees < hi_x)) >= 0.85, a_nees


# ---------------------------------------------------------------------------------------------
# The EMT simulator's truth.


def test_filters_track_the_emt_truth_on_a_tiny_sweep(kundur_sweep):
    """``rotorgen sweep`` of one kundur-omib condition (fault at L2's HT end, L2 tripped after
    0.05-0.20 s, 0.4 s runs): every scenario, both filters, both models; no run diverges.

    Subtransient model: RMSE < 2.5° and worst < 6° (measured 1.3° and 3.6°). The bound: the
    model leaves out the stator's DC offset, whose braking torque during the fault (0.25 pu in
    the EMT truth against 0.02 pu in the phasor model) would alone move δ by
    ½·(0.25/2H)·ω0·t² = 3.9° in 0.1 s if no report corrected it; the worst error may be 1.5x
    that, the RMSE (runs mostly outside the fault) 2/3 of it. Two-axis model: RMSE < 10°
    (measured 5-8°, worse than the classical model's 4.3° on these runs: the fault's reports
    push it along the δ-E' ambiguity, module docstring of rotorest.baselines.kalman)."""
    from rotorest.dataset import Dataset

    ds = Dataset(kundur_sweep("kalman"))
    everything = np.arange(len(ds.scenarios))
    noise = kalman_eval.dataset_noise(ds)
    for sub, rmse_deg, worst_deg in ((True, 2.5, 6.0), (False, 10.0, 15.0)):
        m = kalman.plant_machine("kundur-omib", subtransient=sub)
        for kind in ("ekf", "ukf"):
            r = kalman_eval.run_filter(ds, everything, kind, m, noise, DT_S)
            d = r.stats["delta_deg"]
            assert r.stats["diverged"] == 0, r.stats
            assert d["rmse"] < rmse_deg, (kind, sub, d)
            assert max(abs(d["min"]), abs(d["max"])) < worst_deg, (kind, sub, d)
            assert r.stats["omega_pu"]["std"] < 1e-3, r.stats["omega_pu"]


def test_plant_machine_puts_delta_in_the_truth_frame(kundur_sweep):
    """The first report's steady state gives the EMT's δ (docs/conventions.md frame) with no
    fitted offset: the transformer's 30° (YNd1) and X_T are the case file's."""
    from rotorest.dataset import Dataset

    ds = Dataset(kundur_sweep("kalman"))
    m = kalman.plant_machine("kundur-omib")
    assert m.phase_shift_rad == pytest.approx(math.radians(30.0))
    voltage, currents = kalman_eval.pmu_signals(ds)
    v, i, _, _ = kalman_eval.plant_phasors(ds, 0, voltage, currents)
    vm, im = m.from_pmu(v, i)
    x0, _, pm = m.steady_state(vm[0], im[0])
    truth = ds.table("truth").scenario(0)
    d0 = truth[0, ds.table("truth").columns.index("delta_coi_rad")]
    assert abs(math.degrees(x0[0] - d0)) < 0.01
    assert pm == pytest.approx(1100.0 / 2220.0, rel=2e-3)


def test_mis_reduced_units_are_one_equivalent_machine():
    """Five alike 210 MVA units behind five 150 MVA, j0.1 transformers: one 1050 MVA machine,
    transformers in parallel j0.1·1050/750 = j0.14 on its base, no q transient circuit (the
    one-axis model: three states)."""
    m = kalman.plant_machine("mis-reduced")
    assert m.s_mva == pytest.approx(1050.0)
    assert m.x_t_pu == pytest.approx(0.14)
    assert m.xd_p_pu == pytest.approx(0.24 + 0.14)
    assert m.xq_p_pu == m.xq_pu == pytest.approx(0.43 + 0.14)
    assert m.state_names == ["delta_rad", "omega_pu", "eq_p_pu"]
    assert m.current_scale == pytest.approx(100.0 / 1050.0)


def test_old_baseline_module_still_imports():
    assert baseline.positive_sequence is baselines.positive_sequence
