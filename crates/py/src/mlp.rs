//! `rotorest._rotorest.Estimator`: the `mlp-infer` streaming estimator for any model within a
//! generous compiled capacity (so whatever `rotorest.export` writes for the thesis experiments
//! loads), in float32 (as relays run it) or float64. The float32 models of the thesis's shapes
//! run on compiled-size nets instead (the same bits, about twice as fast).

use std::path::PathBuf;

use mlp_infer::{BoundedNets, COLUMN_COUNT, COLUMNS, Estimate, Mlp2, NetSet, PushError, Real};
use numpy::{PyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

/// Capacity: 4 nets of up to 8192 parameters, layers up to 128 wide, 8 layers, inputs back to
/// `@t-15`. The thesis's largest (90-input, two hidden layers of 30) needs 3 700 parameters.
const PARAMS: usize = 8192;
const WIDTH: usize = 128;
const LAYERS: usize = 8;
const NETS: usize = 4;
const HISTORY: usize = 16;

type Core<T> = mlp_infer::Estimator<T, BoundedNets<T, PARAMS, WIDTH, LAYERS, NETS>, HISTORY>;

/// Compiled-size estimators for the shapes `rotorest.experiments` trains most: the thesis's
/// three 60-10-10 nets (polar or rectangular inputs at t and t−2) and rotorest's best
/// estimator, one 90-32-32-3 net. A model of another shape runs on [`Core`].
type Thesis = mlp_infer::Estimator<
    f32,
    (
        Mlp2<f32, 60, 10, 10, 1>,
        Mlp2<f32, 60, 10, 10, 1>,
        Mlp2<f32, 60, 10, 10, 1>,
    ),
    3,
>;
type MultiRect = mlp_infer::Estimator<f32, (Mlp2<f32, 90, 32, 32, 3>,), 3>;

/// What a Python `Estimator` runs: one of the estimators above behind one interface.
trait Engine: Send + Sync {
    fn push(&mut self, report: &[f64; COLUMN_COUNT]) -> Result<Option<PyEstimate>, PushError>;
    fn reset(&mut self);
    fn warmup_remaining(&self) -> usize;
}

impl<T: Real, N: NetSet<T> + Send + Sync, const D: usize> Engine for mlp_infer::Estimator<T, N, D> {
    fn push(&mut self, report: &[f64; COLUMN_COUNT]) -> Result<Option<PyEstimate>, PushError> {
        let r: [T; COLUMN_COUNT] = report.map(T::from_f64);
        mlp_infer::Estimator::push(self, &r).map(|o| o.as_ref().map(to_py))
    }
    fn reset(&mut self) {
        mlp_infer::Estimator::reset(self)
    }
    fn warmup_remaining(&self) -> usize {
        mlp_infer::Estimator::warmup_remaining(self)
    }
}

/// The widths of each net of a bounded estimator, input first.
fn widths<T: Real>(core: &Core<T>) -> Vec<Vec<u32>> {
    core.nets()
        .nets()
        .iter()
        .map(|n| n.widths().as_slice().to_vec())
        .collect()
}

/// The fastest engine for `bytes`, already loaded as `bounded`: a compiled-size one when the
/// model has its shape (its `from_safetensors` refuses any other), else `bounded` itself.
fn engine_f32(bytes: &[u8], bounded: Box<Core<f32>>) -> Box<dyn Engine> {
    if let Ok(e) = Thesis::from_safetensors(bytes) {
        return Box::new(e);
    }
    if let Ok(e) = MultiRect::from_safetensors(bytes) {
        return Box::new(e);
    }
    bounded
}

/// Streaming rotor-state estimator loaded from a ``rotorest-mlp`` safetensors file
/// (docs/model-format.md).
///
/// ``Estimator(model, dtype="float32")``: ``model`` is the file's bytes or its path.
/// ``push(report)`` takes the 30 PMU quantities of one report in ``COLUMNS`` order and returns an
/// ``Estimate`` or ``None`` while too few reports are held; ``run(reports)`` does the same for an
/// ``(n, 30)`` array and returns a dict of ``(n,)`` arrays (NaN where no estimate).
#[pyclass(module = "rotorest._rotorest", name = "Estimator")]
pub struct PyEstimator {
    engine: Box<dyn Engine>,
    dtype: &'static str,
    layer_widths: Vec<Vec<u32>>,
    reports_needed: usize,
}

/// One estimate; fields the model does not produce are ``None``.
#[pyclass(module = "rotorest._rotorest", name = "Estimate", frozen, get_all)]
#[derive(Debug, Clone)]
pub struct PyEstimate {
    /// Rotor angle δ(t), rad, unwrapped across reports.
    delta_rad: Option<f64>,
    /// Rotor speed ω(t), pu.
    omega_pu: Option<f64>,
    /// δ(t+1), rad.
    delta_next_rad: Option<f64>,
    /// ω(t+1), pu.
    omega_next_pu: Option<f64>,
    /// |(sin δ, cos δ)| as the nets give it (≈ 1 in distribution).
    sin_cos_norm: Option<f64>,
    /// The nets' raw outputs.
    sin_delta: Option<f64>,
    cos_delta: Option<f64>,
    sin_delta_next: Option<f64>,
    cos_delta_next: Option<f64>,
    /// First estimate after a rejected (non-finite) report.
    after_gap: bool,
}

impl std::fmt::Debug for PyEstimator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.__repr__())
    }
}

#[pymethods]
impl PyEstimate {
    fn __repr__(&self) -> String {
        format!("{self:?}").replacen("PyEstimate", "Estimate", 1)
    }
}

fn to_py<T: Real>(e: &Estimate<T>) -> PyEstimate {
    let f = |v: Option<T>| v.map(Real::to_f64);
    PyEstimate {
        delta_rad: f(e.delta_rad),
        omega_pu: f(e.omega_pu),
        delta_next_rad: f(e.delta_next_rad),
        omega_next_pu: f(e.omega_next_pu),
        sin_cos_norm: f(e.sin_cos_norm),
        sin_delta: f(e.net_outputs[0]),
        cos_delta: f(e.net_outputs[1]),
        sin_delta_next: f(e.net_outputs[3]),
        cos_delta_next: f(e.net_outputs[4]),
        after_gap: e.after_gap,
    }
}

/// Columns of `run`'s result, in order.
const FIELDS: [&str; 9] = [
    "delta_rad",
    "omega_pu",
    "delta_next_rad",
    "omega_next_pu",
    "sin_cos_norm",
    "sin_delta",
    "cos_delta",
    "sin_delta_next",
    "cos_delta_next",
];

fn row(e: &PyEstimate) -> [f64; 9] {
    [
        e.delta_rad,
        e.omega_pu,
        e.delta_next_rad,
        e.omega_next_pu,
        e.sin_cos_norm,
        e.sin_delta,
        e.cos_delta,
        e.sin_delta_next,
        e.cos_delta_next,
    ]
    .map(|v| v.unwrap_or(f64::NAN))
}

impl PyEstimator {
    fn push_f64(&mut self, report: &[f64; COLUMN_COUNT]) -> PyResult<Option<PyEstimate>> {
        self.engine
            .push(report)
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }
}

/// A report from a list of 30 floats by borrowing its items (faster than the generic sequence
/// conversion, which the other inputs, e.g. numpy arrays and tuples, still take).
fn report_of(obj: &Bound<'_, PyAny>) -> PyResult<[f64; COLUMN_COUNT]> {
    if let Ok(list) = obj.cast::<PyList>() {
        if list.len() != COLUMN_COUNT {
            return Err(PyValueError::new_err(format!(
                "a report has {COLUMN_COUNT} values, got {}",
                list.len()
            )));
        }
        let mut r = [0.0; COLUMN_COUNT];
        for (v, item) in r.iter_mut().zip(list.iter()) {
            *v = item.extract()?;
        }
        return Ok(r);
    }
    obj.extract()
}

#[pymethods]
impl PyEstimator {
    #[new]
    #[pyo3(signature = (model, dtype = "float32"))]
    fn new(model: &Bound<'_, PyAny>, dtype: &str) -> PyResult<Self> {
        let bytes: Vec<u8> = if let Ok(b) = model.cast::<PyBytes>() {
            b.as_bytes().to_vec()
        } else if let Ok(b) = model.extract::<Vec<u8>>() {
            b
        } else {
            let path: PathBuf = model.extract().map_err(|_| {
                PyValueError::new_err("model must be bytes or a path to a .safetensors file")
            })?;
            std::fs::read(&path)
                .map_err(|e| PyOSError::new_err(format!("cannot read '{}': {e}", path.display())))?
        };
        let err = |e: mlp_infer::LoadError| PyValueError::new_err(format!("invalid model: {e}"));
        // The bounded estimator loads every valid model and names what is wrong with the others;
        // a compiled-size one then takes its place where the shape allows.
        let (engine, dtype, layer_widths, reports_needed): (Box<dyn Engine>, _, _, _) = match dtype
        {
            "float32" | "f32" => {
                let mut c = Box::new(Core::<f32>::empty());
                c.load(&bytes).map_err(err)?;
                let (w, n) = (widths(&c), c.reports_needed());
                (engine_f32(&bytes, c), "float32", w, n)
            }
            "float64" | "f64" => {
                let mut c = Box::new(Core::<f64>::empty());
                c.load(&bytes).map_err(err)?;
                let (w, n) = (widths(&c), c.reports_needed());
                (c, "float64", w, n)
            }
            other => {
                return Err(PyValueError::new_err(format!(
                    "dtype '{other}' is not supported: use 'float32' or 'float64'"
                )));
            }
        };
        Ok(PyEstimator {
            engine,
            dtype,
            layer_widths,
            reports_needed,
        })
    }

    /// One report (30 floats in ``COLUMNS`` order) → ``Estimate`` or ``None`` while warming up.
    /// Raises ``ValueError`` for a non-finite input the model uses (the lag history restarts) or a
    /// non-finite net output.
    fn push(&mut self, report: &Bound<'_, PyAny>) -> PyResult<Option<PyEstimate>> {
        self.push_f64(&report_of(report)?)
    }

    /// ``push`` over the rows of an ``(n, 30)`` array without the GIL; returns a dict of ``(n,)``
    /// float64 arrays (NaN where no estimate: warm-up rows or outputs the model lacks) and a
    /// boolean ``valid``. Raises ``ValueError`` naming the row on the first error.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        reports: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let view = reports.as_array();
        if view.ncols() != COLUMN_COUNT {
            return Err(PyValueError::new_err(format!(
                "reports must have {COLUMN_COUNT} columns, got {}",
                view.ncols()
            )));
        }
        let rows: Vec<[f64; COLUMN_COUNT]> = view
            .rows()
            .into_iter()
            .map(|r| std::array::from_fn(|c| r[c]))
            .collect();
        let (cols, valid) = py
            .detach(|| {
                let mut cols = vec![Vec::with_capacity(rows.len()); FIELDS.len()];
                let mut valid = Vec::with_capacity(rows.len());
                for (i, r) in rows.iter().enumerate() {
                    let e = self.push_f64(r).map_err(|e| format!("row {i}: {e}"))?;
                    let values = e.as_ref().map_or([f64::NAN; 9], row);
                    for (col, v) in cols.iter_mut().zip(values) {
                        col.push(v);
                    }
                    valid.push(e.is_some());
                }
                Ok::<_, String>((cols, valid))
            })
            .map_err(PyValueError::new_err)?;
        let out = PyDict::new(py);
        for (name, col) in FIELDS.iter().zip(cols) {
            out.set_item(name, PyArray1::from_vec(py, col))?;
        }
        out.set_item("valid", PyArray1::from_vec(py, valid))?;
        Ok(out)
    }

    /// Forgets the report history and δ's unwrap state.
    fn reset(&mut self) {
        self.engine.reset();
    }

    /// Reports needed before the first estimate (deepest lag + 1).
    #[getter]
    fn reports_needed(&self) -> usize {
        self.reports_needed
    }

    /// Reports still needed before estimates come out.
    #[getter]
    fn warmup_remaining(&self) -> usize {
        self.engine.warmup_remaining()
    }

    /// ``"float32"`` or ``"float64"``.
    #[getter]
    fn dtype(&self) -> &'static str {
        self.dtype
    }

    /// Layer widths of each net, input first, in file order.
    #[getter]
    fn layer_widths(&self) -> Vec<Vec<u32>> {
        self.layer_widths.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Estimator(dtype='{}', layers={:?})",
            self.dtype(),
            self.layer_widths()
        )
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEstimator>()?;
    m.add_class::<PyEstimate>()?;
    m.add("COLUMNS", COLUMNS.to_vec())?;
    m.add("MLP_FORMAT", mlp_infer::FORMAT_NAME)?;
    m.add("MLP_FORMAT_VERSION", mlp_infer::FORMAT_VERSION)?;
    Ok(())
}
