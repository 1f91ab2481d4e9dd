//! `_rotorest.simulate` and `_rotorest.cct`: `rotorgen simulate` and `rotorgen cct` from Python,
//! one scenario of a case on the EMT engine (the `study` crate), run without the GIL.
//!
//! Tables come back as `{"columns", "values"}` with `values` a C-contiguous `(rows, columns)`
//! float64 array whose column names are the dataset's (docs/dataset.md §3.3), so code written
//! for a sweep's tables works on one simulation.

use numpy::PyArray2;
use numpy::ndarray::Array2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use study::{Outcome, Scenario};

use crate::case;

/// The scenario keywords every call shares; `None` takes the case's `[scenario]` default.
struct ScenarioArgs<'a> {
    level: Option<String>,
    topology: Option<String>,
    fault: &'a str,
    place: Option<String>,
    clearing: Option<String>,
    duration_s: Option<f64>,
    t_end_s: Option<f64>,
    step_s: Option<f64>,
}

impl ScenarioArgs<'_> {
    fn scenario(self, case: &cases::Case) -> PyResult<Scenario> {
        let mut s = Scenario::defaults(case);
        let fault = match self.fault {
            "3ph" => Some(cases::FaultKind::ThreePhase),
            "1ph" => Some(cases::FaultKind::SinglePhase),
            "none" => None,
            other => {
                return Err(PyValueError::new_err(format!(
                    "fault '{other}': expected '3ph', '1ph' or 'none'"
                )));
            }
        };
        s.fault = fault;
        if let Some(v) = self.level {
            s.level = v;
        }
        if let Some(v) = self.topology {
            s.topology = v;
        }
        if let Some(v) = self.place {
            s.place = v;
        }
        if let Some(v) = self.clearing {
            s.clearing = v;
        }
        if let Some(v) = self.duration_s {
            s.duration_s = v;
        }
        if let Some(v) = self.t_end_s {
            s.t_end_s = v;
        }
        if let Some(v) = self.step_s {
            s.step_s = v;
        }
        Ok(s)
    }
}

fn study_error(e: &study::StudyError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A non-finite number as `None`, as `rotorgen --json` writes `null`.
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// A table from named columns of equal length, transposed to row-major.
fn table<'py>(py: Python<'py>, columns: Vec<(String, &[f64])>) -> PyResult<Bound<'py, PyDict>> {
    let rows = columns.first().map_or(0, |(_, v)| v.len());
    let n = columns.len();
    let mut values = vec![0.0; rows * n];
    for (c, (name, col)) in columns.iter().enumerate() {
        if col.len() != rows {
            return Err(PyValueError::new_err(format!(
                "column '{name}' has {} rows, expected {rows}",
                col.len()
            )));
        }
        for (r, v) in col.iter().enumerate() {
            values[r * n + c] = *v;
        }
    }
    let d = PyDict::new(py);
    let names: Vec<String> = columns.into_iter().map(|(name, _)| name).collect();
    d.set_item("columns", names)?;
    let array = Array2::from_shape_vec((rows, n), values).expect("rows × columns values");
    d.set_item("values", PyArray2::from_owned_array(py, array))?;
    Ok(d)
}

/// Machine truth with the dataset's column names (`study::SweepRunner`'s truth table).
fn truth_table<'py>(py: Python<'py>, out: &Outcome) -> PyResult<Bound<'py, PyDict>> {
    let t = &out.truth;
    let mut columns: Vec<(String, &[f64])> = vec![
        ("time_s".into(), &t.t_s),
        ("delta_coi_rad".into(), &t.delta_coi_rad),
        ("omega_coi_pu".into(), &t.omega_coi_pu),
    ];
    for (k, machine) in t.machines.iter().enumerate() {
        let m = machine.to_lowercase();
        columns.push((format!("delta_{m}_rad"), &t.delta_rad[k]));
        columns.push((format!("omega_{m}_pu"), &t.omega_pu[k]));
        columns.push((format!("pe_{m}_pu"), &t.pe_pu[k]));
        columns.push((format!("pm_{m}_pu"), &t.pm_pu[k]));
        columns.push((format!("efd_{m}_pu"), &t.efd_pu[k]));
    }
    table(py, columns)
}

/// PMU reports: `time_s`, the phasor columns, `frequency_hz` (the dataset's `pmu` table,
/// without the sweep's optional noise).
fn pmu_table<'py>(py: Python<'py>, out: &Outcome) -> PyResult<Bound<'py, PyDict>> {
    let ph = &out.phasors;
    let mut columns: Vec<(String, &[f64])> = vec![("time_s".into(), &ph.t_s)];
    for (name, values) in ph.columns.iter().zip(&ph.values) {
        columns.push((name.clone(), values));
    }
    columns.push(("frequency_hz".into(), &ph.frequency_hz));
    table(py, columns)
}

/// Every simulation step of the PMU's channels, SI units in the names (`v_bus2000_a_v`).
fn waveform_table<'py>(py: Python<'py>, out: &Outcome) -> PyResult<Bound<'py, PyDict>> {
    let w = &out.waveforms;
    let mut columns: Vec<(String, &[f64])> = vec![("time_s".into(), &w.t_s)];
    for ((name, unit), samples) in w.names.iter().zip(&w.units).zip(&w.samples) {
        columns.push((format!("{name}_{}", unit.to_lowercase()), samples));
    }
    table(py, columns)
}

fn summary_dict<'py>(py: Python<'py>, s: &study::Summary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("stable", s.stable)?;
    d.set_item("delta0_deg", finite(s.delta0_deg))?;
    d.set_item("delta_max_deg", finite(s.delta_max_deg))?;
    d.set_item("omega_max_pu", finite(s.omega_max_pu))?;
    d.set_item("pole_slip_time_s", s.pole_slip_time_s.and_then(finite))?;
    d.set_item("sim_seconds", finite(s.sim_seconds))?;
    d.set_item("wall_seconds", finite(s.wall_seconds))?;
    Ok(d)
}

fn scenario_dict<'py>(py: Python<'py>, s: &Scenario) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("level", &s.level)?;
    d.set_item("topology", &s.topology)?;
    d.set_item("place", &s.place)?;
    d.set_item("fault", s.fault.map_or("none", |f| f.as_str()))?;
    d.set_item("clearing", &s.clearing)?;
    d.set_item("duration_s", s.duration_s)?;
    d.set_item("t_end_s", s.t_end_s)?;
    d.set_item("step_s", s.step_s)?;
    Ok(d)
}

/// One scenario of ``case`` (a built-in name or a case TOML path) on the EMT engine, without
/// the GIL. Keywords left ``None`` take the case's ``[scenario]`` defaults.
///
/// Returns ``{"case", "scenario", "summary", "truth", "pmu", "waveforms"}``: ``summary`` has the
/// keys of ``rotorgen simulate --json``; ``truth`` and ``pmu`` are tables
/// ``{"columns", "values"}`` named as in the dataset, one row per PMU report; ``waveforms`` is
/// every step of the PMU's channels. ``pmu`` and ``waveforms`` are ``None`` unless asked for.
/// A run that records anything (``pmu`` or ``waveforms``) goes to ``t_end_s`` even after a pole
/// slip, like ``rotorgen simulate --out``; otherwise it stops at the first pole slip, like
/// ``rotorgen simulate`` without ``--out``, and so gives the same summary.
#[pyfunction(name = "simulate")]
#[pyo3(signature = (case, *, level = None, topology = None, fault = "3ph", place = None, clearing = None, duration_s = None, t_end_s = None, step_s = None, waveforms = false, pmu = true))]
#[allow(clippy::too_many_arguments)]
fn run_simulate<'py>(
    py: Python<'py>,
    case: &Bound<'py, PyAny>,
    level: Option<String>,
    topology: Option<String>,
    fault: &str,
    place: Option<String>,
    clearing: Option<String>,
    duration_s: Option<f64>,
    t_end_s: Option<f64>,
    step_s: Option<f64>,
    waveforms: bool,
    pmu: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let case = case::load(case)?;
    let args = ScenarioArgs {
        level,
        topology,
        fault,
        place,
        clearing,
        duration_s,
        t_end_s,
        step_s,
    };
    let scenario = args.scenario(&case)?;
    let record = pmu || waveforms;
    let options = study::RunOptions {
        record_waveforms: record,
        stop_on_loss_of_synchronism: !record,
        ..Default::default()
    };
    let out = py
        .detach(|| study::simulate(&case, &scenario, &options))
        .map_err(|e| study_error(&e))?;
    let d = PyDict::new(py);
    d.set_item("case", &case.case.name)?;
    d.set_item("scenario", scenario_dict(py, &scenario)?)?;
    d.set_item("summary", summary_dict(py, &out.summary)?)?;
    d.set_item("truth", truth_table(py, &out)?)?;
    d.set_item(
        "pmu",
        if pmu {
            Some(pmu_table(py, &out)?)
        } else {
            None
        },
    )?;
    d.set_item(
        "waveforms",
        if waveforms {
            Some(waveform_table(py, &out)?)
        } else {
            None
        },
    )?;
    Ok(d)
}

/// The critical clearing time of one condition by bisection on the fault duration (``rotorgen
/// cct``), without the GIL.
///
/// Durations are searched in ``[min_s, max_s]`` to ``tolerance_s``; ``max_s`` defaults to the
/// CLI's bound, a cycle before the run ends and at most 1 s. Returns ``{"cct_s", "simulations"}``
/// as ``rotorgen cct --json`` prints it, plus ``"status"`` (``"found"``, ``"none-below"``:
/// stable up to ``max_s``, ``"unstable-at-lower"``: unstable even at ``min_s``) and
/// ``"unstable_s"`` (the shortest unstable duration tried, when found).
#[pyfunction(name = "cct")]
#[pyo3(signature = (case, *, level = None, topology = None, fault = "3ph", place = None, clearing = None, t_end_s = None, step_s = None, min_s = 0.0, max_s = None, tolerance_s = 1e-3))]
#[allow(clippy::too_many_arguments)]
fn run_cct<'py>(
    py: Python<'py>,
    case: &Bound<'py, PyAny>,
    level: Option<String>,
    topology: Option<String>,
    fault: &str,
    place: Option<String>,
    clearing: Option<String>,
    t_end_s: Option<f64>,
    step_s: Option<f64>,
    min_s: f64,
    max_s: Option<f64>,
    tolerance_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let case = case::load(case)?;
    let args = ScenarioArgs {
        level,
        topology,
        fault,
        place,
        clearing,
        duration_s: Some(0.0),
        t_end_s,
        step_s,
    };
    let scenario = args.scenario(&case)?;
    if scenario.fault.is_none() {
        return Err(PyValueError::new_err(
            "a critical clearing time needs a fault: fault='3ph' or '1ph'",
        ));
    }
    let upper_s = max_s.unwrap_or_else(|| {
        // The CLI's bound; a run too short for any fault gives 0 and the check below refuses it.
        (scenario.t_end_s - case.fault.t_on_s - 2.0 / case.case.f_hz).clamp(0.0, 1.0)
    });
    // Written so that a NaN bound fails the check too.
    let usable = tolerance_s > 0.0 && min_s >= 0.0 && upper_s > min_s;
    if !usable {
        return Err(PyValueError::new_err(format!(
            "cct search bounds: need 0 <= min_s < max_s and tolerance_s > 0, got min_s = {min_s}, \
             max_s = {upper_s}, tolerance_s = {tolerance_s}"
        )));
    }
    case.plan(&scenario.with_duration(upper_s).request())
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let options = study::CctOptions {
        lower_s: min_s,
        upper_s,
        resolution_s: tolerance_s,
    };
    let search = py
        .detach(|| study::find_cct(&case, &scenario, &options))
        .map_err(|e| study_error(&e))?;
    let d = PyDict::new(py);
    d.set_item("cct_s", search.cct.cct_s())?;
    d.set_item("simulations", search.simulations)?;
    let (status, unstable_s) = match search.cct {
        study::Cct::Found { unstable_s, .. } => ("found", Some(unstable_s)),
        study::Cct::NoneBelow { .. } => ("none-below", None),
        study::Cct::UnstableAtLower { .. } => ("unstable-at-lower", None),
    };
    d.set_item("status", status)?;
    d.set_item("unstable_s", unstable_s)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run_cct, m)?)?;
    Ok(())
}
