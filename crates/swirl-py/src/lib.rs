//! `swirl._swirl`: the native half of the `swirl` Python package.
//!
//! Every function here is a thin layer over the Rust crates: it converts
//! numpy arrays and keyword parameters into the crates' own types, runs the
//! crates' code with the GIL released, and converts the results back. The
//! Python half (`python/swirl`) adds the keyword-argument API, the
//! Gymnasium environments and the wrapper.
//!
//! Errors: every Rust error becomes a one-line `ValueError` carrying the
//! crate's message; a Rust panic is caught at the boundary and becomes a
//! `ValueError` too (it is a bug, but it never takes the interpreter down).
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Arc, Mutex};

use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArrayDyn,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use swirl_core::io::{self, Format};
use swirl_core::{
    Demonstration, EllipsoidRegion, Env, LearningCurve, Policy, PolicyTask, RewardSeq,
    Segmentation, Stage, StepOutcome, TrainBudget, Trajectory, TransitionRegion, as_dyn,
};
use swirl_envs::{DomainConfig, VecBuffers, VecEnv, VecSnapshot};
use swirl_lab::preset::Preset;
use swirl_policy::{
    QLearner, QModel, QParams, QPolicy, RewardMode, SvmLearner, SvmParams, SvmPolicy, argmax_first,
    potential,
};
use swirl_reward::{
    LearnedRewards, MaxEntLearner, MaxEntParams, QuadraticLearner, QuadraticParams,
};
use swirl_segment::{SegmentParams, TscSegmenter};

type BoxError = Box<dyn std::error::Error + Send + Sync>;
type Res<T> = std::result::Result<T, BoxError>;

/// A Rust error as the one-line `ValueError` Python sees.
fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string().replace('\n', " "))
}

fn to_py<T>(r: Res<T>) -> PyResult<T> {
    r.map_err(value_error)
}

/// A non-negative integer argument named `name`, range-checked before any
/// conversion: `TypeError` for a non-integer (a float such as `1.7`
/// included), `ValueError` naming the argument for a negative value or one
/// above `max`.
fn index_arg(x: &Bound<'_, PyAny>, name: &str, max: u64) -> PyResult<u64> {
    let py = x.py();
    let i = py
        .import("operator")?
        .getattr("index")?
        .call1((x,))
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "{name} must be an integer, got {}",
                x.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ))
        })?;
    if i.lt(0)? {
        return Err(PyValueError::new_err(format!(
            "{name} must be non-negative, got {i}"
        )));
    }
    match i.extract::<u64>() {
        Ok(v) if v <= max => Ok(v),
        _ => Err(PyValueError::new_err(format!(
            "{name} must be at most {max}, got {i}"
        ))),
    }
}

/// Why a bridged Python environment stopped the Rust learner: the Python
/// error is in the environment's error slot.
struct BridgeAbort;

/// Run `f` with the GIL released, turning a panic into a `ValueError` and a
/// bridged environment's Python error into that error.
fn run_detached<T: Send>(
    py: Python<'_>,
    slot: Option<&ErrSlot>,
    f: impl FnOnce() -> Res<T> + Send,
) -> PyResult<T> {
    let out = py.detach(|| catch_unwind(AssertUnwindSafe(f)));
    if let Some(slot) = slot
        && let Some(e) = slot.lock().map(|mut s| s.take()).unwrap_or(None)
    {
        return Err(e);
    }
    match out {
        Ok(r) => to_py(r),
        Err(payload) => {
            if payload.downcast_ref::<BridgeAbort>().is_some() {
                return Err(PyValueError::new_err(
                    "the Python environment failed (its error was lost)",
                ));
            }
            let msg = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyValueError::new_err(format!(
                "internal error (a bug; please report it): {}",
                msg.replace('\n', " ")
            )))
        }
    }
}

// ---------------------------------------------------------------- params

/// `base` with the keys of the JSON object `overrides` replaced, then
/// deserialized (unknown keys are rejected by the type's own serde rules).
fn merged<T: Serialize + DeserializeOwned>(base: &T, overrides: &Value, what: &str) -> Res<T> {
    let mut v = serde_json::to_value(base)?;
    if let (Value::Object(m), Value::Object(o)) = (&mut v, overrides) {
        for (k, x) in o {
            m.insert(k.clone(), x.clone());
        }
    } else if !overrides.is_null() {
        return Err(format!("{what}: parameters must be a dict").into());
    }
    serde_json::from_value(v).map_err(|e| format!("{what}: {e}").into())
}

fn parse_overrides(json: Option<&str>) -> Res<Value> {
    match json {
        None => Ok(Value::Null),
        Some(s) => Ok(serde_json::from_str(s)?),
    }
}

/// Phase I parameters: the base (`default`, `plain` or a preset name) with
/// the overrides. `kernel` may be given as the string `"rbf"` (with `gamma`
/// as its own key), as on the command line.
fn segment_params(base: Option<&str>, overrides: &Value) -> Res<SegmentParams> {
    let base = match base {
        None | Some("default") => SegmentParams::default(),
        Some("plain") => SegmentParams::plain(),
        Some(name) => Preset::load(name)?.segment,
    };
    let mut o = overrides.clone();
    if let Value::Object(m) = &mut o {
        let gamma = m.remove("gamma");
        match (m.get("kernel").cloned(), gamma) {
            (Some(Value::String(k)), g) if k.eq_ignore_ascii_case("rbf") => {
                m.insert(
                    "kernel".into(),
                    serde_json::json!({"rbf": {"gamma": g.unwrap_or(Value::Null)}}),
                );
            }
            (Some(Value::String(k)), None) if k.eq_ignore_ascii_case("linear") => {
                m.insert("kernel".into(), Value::String("linear".into()));
            }
            (Some(Value::String(k)), Some(_)) if k.eq_ignore_ascii_case("linear") => {
                return Err("gamma needs kernel=\"rbf\"".into());
            }
            (None, Some(g)) => match base.kernel {
                swirl_segment::Kernel::Rbf { .. } => {
                    m.insert("kernel".into(), serde_json::json!({"rbf": {"gamma": g}}));
                }
                swirl_segment::Kernel::Linear => return Err("gamma needs kernel=\"rbf\"".into()),
            },
            _ => {}
        }
    }
    let p: SegmentParams = merged(&base, &o, "segment parameters")?;
    p.validate()?;
    Ok(p)
}

// ---------------------------------------------------------------- demonstrations

/// Demonstrations from float64 arrays (the Python side converts), with
/// optional column names, source names and actions.
fn demos_from(
    arrays: &[PyReadonlyArrayDyn<'_, f64>],
    columns: Option<Vec<String>>,
    sources: Option<Vec<String>>,
    actions: Option<Vec<Option<Vec<usize>>>>,
) -> Res<Vec<Trajectory>> {
    if arrays.is_empty() {
        return Err("no demonstration given".into());
    }
    if let Some(s) = &sources
        && s.len() != arrays.len()
    {
        return Err(format!("{} sources for {} demonstrations", s.len(), arrays.len()).into());
    }
    if let Some(a) = &actions
        && a.len() != arrays.len()
    {
        return Err(format!(
            "{} action arrays for {} demonstrations",
            a.len(),
            arrays.len()
        )
        .into());
    }
    let mut out = Vec::with_capacity(arrays.len());
    for (i, arr) in arrays.iter().enumerate() {
        let src = sources
            .as_ref()
            .map(|s| s[i].clone())
            .unwrap_or_else(|| format!("demos[{i}]"));
        let view = arr.as_array();
        if view.ndim() != 2 {
            return Err(format!(
                "{src}: expected a 2-D array (steps × features), got a {}-D array of shape {:?}",
                view.ndim(),
                view.shape()
            )
            .into());
        }
        let (n, d) = (view.shape()[0], view.shape()[1]);
        if n == 0 {
            return Err(format!("{src}: no states").into());
        }
        if d == 0 {
            return Err(format!("{src}: a demonstration needs at least one column").into());
        }
        let cols = match &columns {
            Some(c) if c.len() != d => {
                return Err(format!("{src}: {d} columns but {} column names", c.len()).into());
            }
            Some(c) => c.clone(),
            None => (0..d).map(|j| format!("x{j}")).collect(),
        };
        let data: Vec<f64> = view.iter().copied().collect();
        let acts = actions.as_ref().and_then(|a| a[i].clone());
        let t = Trajectory::new(cols, data, acts).map_err(|e| format!("{src}: {e}"))?;
        out.push(t.with_source(src));
    }
    io::check_same_columns(&out)?;
    Ok(out)
}

/// A 1-D vector of floats from a float64 or float32 array or a sequence.
fn vector(x: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if let Ok(a) = x.cast::<PyArray1<f64>>() {
        return Ok(a.readonly().as_array().to_vec());
    }
    if let Ok(a) = x.cast::<PyArray1<f32>>() {
        return Ok(a.readonly().as_array().iter().map(|&v| v as f64).collect());
    }
    if let Ok(kind) = x.getattr("dtype").and_then(|d| d.getattr("kind"))
        && kind.extract::<String>().is_ok_and(|k| k == "c")
    {
        return Err(PyTypeError::new_err(
            "expected real numbers, got a complex array",
        ));
    }
    x.extract::<Vec<f64>>()
        .map_err(|_| value_error("expected a 1-D array or sequence of numbers"))
}

// ---------------------------------------------------------------- Region

/// A sub-goal region: an ellipsoid (mean, covariance, threshold on the
/// squared Mahalanobis distance) with the time interval of its arrivals.
#[pyclass(module = "swirl._swirl", name = "Region", frozen)]
struct PyRegion {
    inner: EllipsoidRegion,
}

#[pymethods]
impl PyRegion {
    /// Centre μ, shape (p,).
    #[getter]
    fn mean<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.center().to_vec().into_pyarray(py)
    }
    /// Covariance Σ, shape (p, p).
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let d = self.inner.dim();
        Array2::from_shape_vec((d, d), self.inner.covariance().to_vec())
            .expect("a region's covariance is d×d")
            .into_pyarray(py)
    }
    /// Time interval `(lo, hi)` of the arrivals, in steps.
    #[getter]
    fn time(&self) -> (f64, f64) {
        let t = self.inner.time();
        (t[0], t[1])
    }
    /// Membership threshold τ on the squared Mahalanobis distance.
    #[getter]
    fn threshold(&self) -> f64 {
        self.inner.threshold()
    }
    /// Whether `x` lies in the region.
    fn contains(&self, x: &Bound<'_, PyAny>) -> PyResult<bool> {
        let x = &vector(x)?[..];
        if x.len() != self.inner.dim() {
            return Err(value_error(format!(
                "a point of dimension {} for a region of dimension {}",
                x.len(),
                self.inner.dim()
            )));
        }
        Ok(self.inner.contains(x))
    }
    /// Pickling and copying: the region's JSON form.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let json = serde_json::to_string(&self.inner).map_err(value_error)?;
        Ok((py.get_type::<PyRegion>().getattr("_from_json")?, (json,)))
    }
    #[staticmethod]
    fn _from_json(text: &str) -> PyResult<PyRegion> {
        let inner: EllipsoidRegion = serde_json::from_str(text).map_err(value_error)?;
        Ok(PyRegion { inner })
    }
    fn __eq__(&self, other: &PyRegion) -> bool {
        self.inner == other.inner
    }
    fn __repr__(&self) -> String {
        let t = self.inner.time();
        format!(
            "Region(dim={}, time=({}, {}), threshold={:.4})",
            self.inner.dim(),
            t[0],
            t[1],
            self.inner.threshold()
        )
    }
}

fn regions_py(regions: &[EllipsoidRegion]) -> Vec<PyRegion> {
    regions
        .iter()
        .map(|r| PyRegion { inner: r.clone() })
        .collect()
}

// ---------------------------------------------------------------- Segmentation

/// Phase I's output: ordered sub-goal regions and, per demonstration, the
/// step at which it reaches each one.
#[pyclass(module = "swirl._swirl", name = "Segmentation", frozen)]
struct PySegmentation {
    inner: Segmentation,
}

#[pymethods]
impl PySegmentation {
    /// The regions in task order.
    #[getter]
    fn regions(&self) -> Vec<PyRegion> {
        regions_py(&self.inner.regions)
    }
    /// `transitions[i][j]`: the step at which demonstration `i` reaches region `j`.
    #[getter]
    fn transitions(&self) -> Vec<Vec<usize>> {
        self.inner.transitions.clone()
    }
    /// Feature names of the regions' space.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.inner.columns.clone()
    }
    /// Length of every demonstration.
    #[getter]
    fn lengths(&self) -> Vec<usize> {
        self.inner.lengths.clone()
    }
    /// Source name of every demonstration.
    #[getter]
    fn sources(&self) -> Vec<String> {
        self.inner.sources.clone()
    }
    /// The segmenter's diagnostics as JSON text (`"null"` when none).
    #[getter]
    fn diagnostics_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner.diagnostics).map_err(value_error)
    }
    /// The JSON text `swirl segment` writes (with its final newline).
    fn to_json(&self) -> PyResult<String> {
        let mut s = to_py(io::to_string(&self.inner, Format::Json).map_err(Into::into))?;
        s.push('\n');
        Ok(s)
    }
    /// Read a segmentation from JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<PySegmentation> {
        let inner: Segmentation =
            to_py(io::from_str(text, Format::Json, "<json>").map_err(Into::into))?;
        Ok(PySegmentation { inner })
    }
    /// Write as JSON or RON (by extension), atomically.
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        to_py(io::write_value(&path, &self.inner, None).map_err(Into::into))
    }
    /// Read a `.json` or `.ron` segmentation file.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<PySegmentation> {
        let inner: Segmentation = to_py(io::read_value(&path).map_err(Into::into))?;
        Ok(PySegmentation { inner })
    }
    fn __len__(&self) -> usize {
        self.inner.len()
    }
    fn __eq__(&self, other: &PySegmentation) -> bool {
        self.inner == other.inner
    }
    /// Pickling and copying: the JSON text of `to_json`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((
            py.get_type::<PySegmentation>().getattr("from_json")?,
            (self.to_json()?,),
        ))
    }
    fn __repr__(&self) -> String {
        format!(
            "Segmentation({} regions, {} demonstrations)",
            self.inner.len(),
            self.inner.transitions.len()
        )
    }
}

/// Phase I (transition state clustering) on numpy demonstrations.
#[pyfunction]
#[pyo3(signature = (demos, columns=None, sources=None, params_json=None, base=None))]
fn segment(
    py: Python<'_>,
    demos: Vec<PyReadonlyArrayDyn<'_, f64>>,
    columns: Option<Vec<String>>,
    sources: Option<Vec<String>>,
    params_json: Option<&str>,
    base: Option<&str>,
) -> PyResult<PySegmentation> {
    let overrides = to_py(parse_overrides(params_json))?;
    let params = to_py(segment_params(base, &overrides))?;
    let demos = to_py(demos_from(&demos, columns, sources, None))?;
    let inner = run_detached(py, None, move || {
        let seg = TscSegmenter::new(params)?.run(&as_dyn(&demos))?;
        Ok(seg)
    })?;
    Ok(PySegmentation { inner })
}

/// The effective Phase I parameters (JSON) for a base and overrides.
#[pyfunction]
#[pyo3(signature = (params_json=None, base=None))]
fn segment_params_json(params_json: Option<&str>, base: Option<&str>) -> PyResult<String> {
    let overrides = to_py(parse_overrides(params_json))?;
    let p = to_py(segment_params(base, &overrides))?;
    serde_json::to_string(&p).map_err(value_error)
}

// ---------------------------------------------------------------- Rewards

/// Phase II's output: one local reward per segment, with its region.
#[pyclass(module = "swirl._swirl", name = "Rewards", frozen)]
struct PyRewards {
    inner: Arc<LearnedRewards>,
}

#[pymethods]
impl PyRewards {
    /// Which learner produced them (`"quadratic"` or `"maxent"`).
    #[getter]
    fn method(&self) -> String {
        self.inner.method().to_string()
    }
    /// Feature names.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.inner.columns().to_vec()
    }
    /// Observation dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    /// The region ending every segment.
    #[getter]
    fn regions(&self) -> Vec<PyRegion> {
        self.inner
            .segments()
            .iter()
            .map(|s| PyRegion {
                inner: s.region.clone(),
            })
            .collect()
    }
    /// The local reward `R_j(x, a)` of segment `segment`.
    #[pyo3(signature = (segment, x, action=None))]
    fn reward(
        &self,
        segment: &Bound<'_, PyAny>,
        x: &Bound<'_, PyAny>,
        action: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<f64> {
        let segment = index_arg(segment, "segment", usize::MAX as u64)? as usize;
        let action = match action {
            Some(a) => index_arg(a, "action", usize::MAX as u64)? as usize,
            None => 0,
        };
        let x = &vector(x)?[..];
        self.check(segment, x)?;
        Ok(self.inner.reward(segment, x, action))
    }
    /// The JSON text `swirl reward` writes (with its final newline).
    fn to_json(&self) -> PyResult<String> {
        let mut s = to_py(io::to_string(&*self.inner, Format::Json).map_err(Into::into))?;
        s.push('\n');
        Ok(s)
    }
    /// Read rewards from JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<PyRewards> {
        let inner: LearnedRewards =
            to_py(io::from_str(text, Format::Json, "<json>").map_err(Into::into))?;
        Ok(PyRewards {
            inner: Arc::new(inner),
        })
    }
    /// Write as JSON or RON (by extension), atomically.
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        to_py(self.inner.write(&path, None).map_err(Into::into))
    }
    /// Read a `.json` or `.ron` rewards file (`swirl reward` output).
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<PyRewards> {
        let inner = to_py(LearnedRewards::read(&path).map_err(Into::into))?;
        Ok(PyRewards {
            inner: Arc::new(inner),
        })
    }
    fn __len__(&self) -> usize {
        self.inner.len()
    }
    /// Pickling and copying: the JSON text of `to_json`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((
            py.get_type::<PyRewards>().getattr("from_json")?,
            (self.to_json()?,),
        ))
    }
    fn __eq__(&self, other: &PyRewards) -> PyResult<bool> {
        Ok(self.to_json()? == other.to_json()?)
    }
    fn __repr__(&self) -> String {
        format!(
            "Rewards({} segments, method={:?}, dim={})",
            self.inner.len(),
            self.inner.method(),
            self.inner.dim()
        )
    }
}

impl PyRewards {
    fn check(&self, segment: usize, x: &[f64]) -> PyResult<()> {
        if segment >= self.inner.len() {
            return Err(value_error(format!(
                "segment {segment} out of range: the rewards have {} segments",
                self.inner.len()
            )));
        }
        if x.len() != self.inner.dim() {
            return Err(value_error(format!(
                "an observation of dimension {} for rewards of dimension {}",
                x.len(),
                self.inner.dim()
            )));
        }
        Ok(())
    }
}

fn domain_config(name: &str, set: &[(String, String)]) -> Res<DomainConfig> {
    let mut c = DomainConfig::from_name(name)?;
    for (k, v) in set {
        c.set(k.trim(), v.trim())?;
    }
    Ok(c)
}

/// Phase II: the model-free quadratic rewards, or MaxEnt-IRL on a domain's
/// dynamics model (`model`).
#[pyfunction]
#[pyo3(signature = (demos, segmentation, model=None, set=None, params_json=None, preset=None, seed=None, columns=None, sources=None))]
#[allow(clippy::too_many_arguments)]
fn learn_rewards(
    py: Python<'_>,
    demos: Vec<PyReadonlyArrayDyn<'_, f64>>,
    segmentation: &PySegmentation,
    model: Option<String>,
    set: Option<Vec<(String, String)>>,
    params_json: Option<&str>,
    preset: Option<String>,
    seed: Option<u64>,
    columns: Option<Vec<String>>,
    sources: Option<Vec<String>>,
) -> PyResult<PyRewards> {
    let overrides = to_py(parse_overrides(params_json))?;
    let demos = to_py(demos_from(&demos, columns, sources, None))?;
    let seg = segmentation.inner.clone();
    let set = set.unwrap_or_default();
    let inner = run_detached(py, None, move || -> Res<LearnedRewards> {
        let dd = as_dyn(&demos);
        match model {
            None => {
                if seed.is_some() {
                    return Err("seed only applies with a model (MaxEnt-IRL)".into());
                }
                if !set.is_empty() {
                    return Err("set only applies with a model (MaxEnt-IRL)".into());
                }
                let base = match &preset {
                    Some(name) => Preset::load(name)?.quadratic,
                    None => QuadraticParams::default(),
                };
                let params = merged(&base, &overrides, "quadratic parameters")?;
                Ok(QuadraticLearner::new(params)?.learn_rewards(&dd, &seg)?)
            }
            Some(name) => {
                let config = domain_config(&name, &set)?;
                let m = config.build_model()?.ok_or_else(|| {
                    format!("domain `{name}` has no dynamics model for MaxEnt-IRL")
                })?;
                let base = match &preset {
                    Some(p) => Preset::load(p)?.maxent,
                    None => MaxEntParams::default(),
                };
                let mut params: MaxEntParams = merged(&base, &overrides, "maxent parameters")?;
                if let Some(s) = seed {
                    params.grid.seed = s;
                }
                Ok(MaxEntLearner::new(params)?.learn_rewards(&dd, &seg, Some(&*m))?)
            }
        }
    })?;
    Ok(PyRewards {
        inner: Arc::new(inner),
    })
}

// ---------------------------------------------------------------- Curve

/// A learning curve: greedy evaluations on the true reward along learning.
#[pyclass(module = "swirl._swirl", name = "Curve", frozen)]
struct PyCurve {
    inner: LearningCurve,
}

#[pymethods]
impl PyCurve {
    /// Learning steps before each evaluation.
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        self.inner
            .points
            .iter()
            .map(|p| p.step)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }
    /// Mean true return of each evaluation.
    #[getter]
    fn mean_return<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner
            .points
            .iter()
            .map(|p| p.mean_return)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }
    /// Success rate of each evaluation.
    #[getter]
    fn success_rate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner
            .points
            .iter()
            .map(|p| p.success_rate)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }
    /// Share of each evaluation's episodes that ended before the step limit.
    #[getter]
    fn ended_early<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner
            .points
            .iter()
            .map(|p| p.ended_early)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }
    /// Learning episodes finished within the budget.
    #[getter]
    fn learning_episodes(&self) -> u64 {
        self.inner.learning_episodes
    }
    /// Learning episodes that completed the task.
    #[getter]
    fn learning_successes(&self) -> u64 {
        self.inner.learning_successes
    }
    /// The paper's AUC: the sum of the mean returns.
    fn auc(&self) -> f64 {
        self.inner.auc()
    }
    /// The best mean return.
    fn max(&self) -> f64 {
        self.inner.max()
    }
    /// The success rate of the last point.
    fn final_success(&self) -> f64 {
        self.inner.final_success()
    }
    /// The CSV `swirl train` writes as `curve.csv`.
    fn to_csv(&self) -> String {
        self.inner.to_csv()
    }
    fn __len__(&self) -> usize {
        self.inner.points.len()
    }
    /// Pickling and copying: the curve's JSON form.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let json = serde_json::to_string(&self.inner).map_err(value_error)?;
        Ok((py.get_type::<PyCurve>().getattr("_from_json")?, (json,)))
    }
    #[staticmethod]
    fn _from_json(text: &str) -> PyResult<PyCurve> {
        let inner: LearningCurve = serde_json::from_str(text).map_err(value_error)?;
        Ok(PyCurve { inner })
    }
    fn __eq__(&self, other: &PyCurve) -> bool {
        self.inner == other.inner
    }
    fn __repr__(&self) -> String {
        format!(
            "Curve({} points, auc={:.4}, max={:.4}, final_success={:.2})",
            self.inner.points.len(),
            self.inner.auc(),
            self.inner.max(),
            self.inner.final_success()
        )
    }
}

// ---------------------------------------------------------------- Policy

/// What `swirl train` writes as the policy (the same serde shape).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Serialize, Deserialize)]
enum PolicyFile {
    Q(QModel),
    Svm(SvmPolicy),
}

#[allow(clippy::large_enum_variant)]
enum PolicyState {
    Q(QPolicy),
    Svm(SvmPolicy),
}

impl PolicyState {
    fn as_policy(&mut self) -> &mut dyn Policy {
        match self {
            PolicyState::Q(p) => p,
            PolicyState::Svm(p) => p,
        }
    }
}

/// A learned greedy policy. A SWIRL policy tracks its stage itself:
/// `reset()` at the start of every episode, then `act(obs)` at every step.
#[pyclass(module = "swirl._swirl", name = "Policy", frozen)]
struct PyPolicy {
    file: PolicyFile,
    state: Mutex<PolicyState>,
    obs_dim: Option<usize>,
    rewards: Option<Arc<LearnedRewards>>,
    segmentation: Option<Segmentation>,
    /// Whether the episode has seen its first observation (`act` since `reset`).
    started: std::sync::atomic::AtomicBool,
}

impl PyPolicy {
    fn new(
        file: PolicyFile,
        rewards: Option<Arc<LearnedRewards>>,
        segmentation: Option<Segmentation>,
        obs_dim: Option<usize>,
    ) -> Res<PyPolicy> {
        let state = match &file {
            PolicyFile::Q(m) => {
                let r: Option<Arc<dyn RewardSeq>> =
                    rewards.clone().map(|r| r as Arc<dyn RewardSeq>);
                PolicyState::Q(QPolicy::new(m.clone(), r)?)
            }
            PolicyFile::Svm(p) => PolicyState::Svm(p.clone()),
        };
        Ok(PyPolicy {
            file,
            state: Mutex::new(state),
            obs_dim,
            rewards,
            segmentation,
            started: std::sync::atomic::AtomicBool::new(false),
        })
    }
}

impl PyPolicy {
    /// `(reached, started)` of a SWIRL policy's episode; `None` otherwise.
    fn episode(&self) -> Option<(usize, bool)> {
        match &*self.state.lock().unwrap() {
            PolicyState::Q(p) if self.rewards.is_some() => Some((
                p.stage().reached(),
                self.started.load(std::sync::atomic::Ordering::Relaxed),
            )),
            _ => None,
        }
    }

    /// Put a fresh SWIRL policy at `reached` sub-goals of an episode that
    /// has (`started`) or has not seen its first observation: the first
    /// observation is never tested, then each region's centre advances the
    /// stage by one, exactly as observations inside the regions would.
    fn restore_episode(&self, reached: usize, started: bool) -> Res<()> {
        let Some(r) = &self.rewards else {
            return Ok(());
        };
        if reached > r.len() || (reached > 0 && !started) {
            return Err(format!(
                "a policy episode at {reached} of {} sub-goals (started: {started}) cannot be restored",
                r.len()
            )
            .into());
        }
        let mut st = self.state.lock().unwrap();
        let p = st.as_policy();
        p.reset();
        if started {
            let segs = r.segments();
            if let Some(first) = segs.first() {
                p.act(first.region.center());
            }
            for s in &segs[..reached] {
                p.act(s.region.center());
            }
            self.started
                .store(true, std::sync::atomic::Ordering::Relaxed);
        }
        if let PolicyState::Q(q) = &*st
            && q.stage().reached() != reached
        {
            return Err("the policy's stage could not be restored".into());
        }
        Ok(())
    }
}

#[pymethods]
impl PyPolicy {
    /// Start a new episode (a SWIRL policy forgets the sub-goals reached).
    fn reset(&self) {
        self.state.lock().unwrap().as_policy().reset();
        self.started
            .store(false, std::sync::atomic::Ordering::Relaxed);
    }
    /// The greedy action for observation `obs`.
    fn act(&self, obs: &Bound<'_, PyAny>) -> PyResult<usize> {
        let x = &vector(obs)?[..];
        if let Some(d) = self.obs_dim
            && x.len() != d
        {
            return Err(value_error(format!(
                "an observation of dimension {} for a policy of dimension {d}",
                x.len()
            )));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(value_error(format!(
                "observation component {i} is not finite ({})",
                x[i]
            )));
        }
        let mut st = self.state.lock().unwrap();
        self.started
            .store(true, std::sync::atomic::Ordering::Relaxed);
        catch_unwind(AssertUnwindSafe(|| st.as_policy().act(x))).map_err(|_| {
            PyValueError::new_err(
                "internal error (a bug; please report it): the policy panicked on this observation",
            )
        })
    }
    /// `"q"` (a greedy Q-policy, SWIRL's or plain Q-learning's) or `"svm"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.file {
            PolicyFile::Q(_) => "q",
            PolicyFile::Svm(_) => "svm",
        }
    }
    /// The rewards the policy tracks its stage with (SWIRL), or `None`.
    #[getter]
    fn rewards(&self) -> Option<PyRewards> {
        self.rewards.clone().map(|inner| PyRewards { inner })
    }
    /// The segmentation Phase I found, when `train` ran Phases I and II.
    #[getter]
    fn segmentation(&self) -> Option<PySegmentation> {
        self.segmentation
            .clone()
            .map(|inner| PySegmentation { inner })
    }
    /// The JSON text `swirl train` writes as `policy.json`.
    fn to_json(&self) -> PyResult<String> {
        let mut s = to_py(io::to_string(&self.file, Format::Json).map_err(Into::into))?;
        s.push('\n');
        Ok(s)
    }
    /// Write the policy as JSON or RON (by extension), atomically: the
    /// file `swirl train` writes as `policy.json`.
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        to_py(io::write_value(&path, &self.file, None).map_err(Into::into))
    }
    /// Read a policy file; a SWIRL policy needs the rewards it was learned with.
    #[staticmethod]
    #[pyo3(signature = (path, rewards=None))]
    fn load(path: std::path::PathBuf, rewards: Option<&PyRewards>) -> PyResult<PyPolicy> {
        let file: PolicyFile = to_py(io::read_value(&path).map_err(Into::into))?;
        policy_with(file, rewards.map(|r| r.inner.clone()), None, None)
    }
    /// Pickling and copying: the policy file, the rewards, the segmentation,
    /// the observation dimension and the episode's stage.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (
            String,
            Option<PyRewards>,
            Option<PySegmentation>,
            Option<usize>,
            Option<(usize, bool)>,
        ),
    )> {
        Ok((
            py.get_type::<PyPolicy>().getattr("_restore")?,
            (
                self.to_json()?,
                self.rewards(),
                self.segmentation(),
                self.obs_dim,
                self.episode(),
            ),
        ))
    }
    #[staticmethod]
    fn _restore(
        json: &str,
        rewards: Option<&PyRewards>,
        segmentation: Option<&PySegmentation>,
        obs_dim: Option<usize>,
        episode: Option<(usize, bool)>,
    ) -> PyResult<PyPolicy> {
        let file: PolicyFile =
            to_py(io::from_str(json, Format::Json, "<policy>").map_err(Into::into))?;
        let p = policy_with(
            file,
            rewards.map(|r| r.inner.clone()),
            segmentation.map(|s| s.inner.clone()),
            obs_dim,
        )?;
        if let Some((reached, started)) = episode {
            to_py(p.restore_episode(reached, started))?;
        }
        Ok(p)
    }
    /// Stable-Baselines3's `predict`: the greedy actions for a batch of
    /// observations `(n, d)` (or one observation `(d,)`), and the recurrent
    /// state to pass back at the next call. A SWIRL policy's state is the
    /// number of sub-goals reached in each episode: where `episode_start`
    /// is true (or `state` is `None`) an episode starts at stage 0 and its
    /// first observation is not tested against a region, as in `act`.
    /// Other policies return `state=None`. The policies are greedy:
    /// `deterministic=False` is refused.
    #[pyo3(signature = (observation, state=None, episode_start=None, deterministic=true))]
    #[allow(clippy::type_complexity)]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        observation: &Bound<'py, PyAny>,
        state: Option<&Bound<'py, PyAny>>,
        episode_start: Option<&Bound<'py, PyAny>>,
        deterministic: bool,
    ) -> PyResult<(Bound<'py, PyAny>, Option<Bound<'py, PyArray1<i64>>>)> {
        if !deterministic {
            return Err(value_error(
                "deterministic=False: the policy is greedy (pass deterministic=True)",
            ));
        }
        let np = py.import("numpy")?;
        if let Ok(kind) = observation.getattr("dtype").and_then(|d| d.getattr("kind"))
            && kind.extract::<String>().is_ok_and(|k| k == "c")
        {
            return Err(PyTypeError::new_err(
                "observation must be real, got a complex array",
            ));
        }
        let arr = np
            .call_method1("asarray", (observation, "float64"))
            .map_err(|_| PyTypeError::new_err("observation must be an array of numbers"))?;
        let arr = arr
            .cast::<numpy::PyArrayDyn<f64>>()
            .map_err(|_| PyTypeError::new_err("observation must be an array of numbers"))?;
        let ro = arr.readonly();
        let view = ro.as_array();
        let (single, n, d) = match view.ndim() {
            1 => (true, 1, view.shape()[0]),
            2 => (false, view.shape()[0], view.shape()[1]),
            k => {
                return Err(value_error(format!(
                    "observation must be one observation (d,) or a batch (n, d), got a {k}-D array"
                )));
            }
        };
        if let Some(want) = self.obs_dim
            && d != want
        {
            return Err(value_error(format!(
                "observation: dimension {d} for a policy of dimension {want}"
            )));
        }
        let data: Vec<f64> = view.iter().copied().collect();
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(value_error(format!(
                "observation: component {} of row {} is not finite ({})",
                i % d.max(1),
                i / d.max(1),
                data[i]
            )));
        }
        let flags = |x: Option<&Bound<'py, PyAny>>, what: &str| -> PyResult<Option<Vec<i64>>> {
            let Some(x) = x.filter(|x| !x.is_none()) else {
                return Ok(None);
            };
            let a = np
                .call_method1("asarray", (x,))?
                .call_method1("reshape", (-1,))?;
            let v: Vec<i64> = a
                .call_method1("astype", ("int64",))?
                .call_method0("tolist")?
                .extract()?;
            let exact: bool = a
                .call_method1("astype", ("int64",))?
                .call_method1("__eq__", (&a,))?
                .call_method0("all")?
                .extract()?;
            if !exact {
                return Err(value_error(format!(
                    "{what} must hold integers or booleans"
                )));
            }
            if v.len() != n {
                return Err(value_error(format!(
                    "{what} has {} entries for {n} observations",
                    v.len()
                )));
            }
            Ok(Some(v))
        };
        let stages = flags(state, "state")?;
        let starts = flags(episode_start, "episode_start")?;
        let mut actions = Vec::with_capacity(n);
        let mut next = Vec::with_capacity(n);
        let mut st = self.state.lock().unwrap();
        for i in 0..n {
            let x = &data[i * d..(i + 1) * d];
            match (&mut *st, &self.rewards) {
                (PolicyState::Q(q), Some(r)) => {
                    let k = r.len();
                    let start = starts.as_ref().is_some_and(|s| s[i] != 0);
                    let mut j = match (&stages, start) {
                        (Some(s), false) => {
                            let j = s[i];
                            if j < 0 || j as usize > k {
                                return Err(value_error(format!(
                                    "state[{i}] = {j}: a stage is between 0 and {k}"
                                )));
                            }
                            j as usize
                        }
                        _ => 0,
                    };
                    if stages.is_some() && !start && j < k && r.region(j).contains(x) {
                        j += 1;
                    }
                    let qv = to_py(q.q_values(x, j).map_err(Into::into))?;
                    actions.push(argmax_first(qv) as i64);
                    next.push(j as i64);
                }
                (PolicyState::Q(q), None) => {
                    let qv = to_py(q.q_values(x, 0).map_err(Into::into))?;
                    actions.push(argmax_first(qv) as i64);
                }
                (PolicyState::Svm(p), _) => {
                    let mut p = p.clone();
                    actions.push(p.act(x) as i64);
                }
            }
        }
        drop(st);
        let acts = actions.into_pyarray(py);
        let acts = if single {
            acts.call_method1("reshape", ((),))?
        } else {
            acts.into_any()
        };
        let state = self.rewards.as_ref().map(|_| next.into_pyarray(py));
        Ok((acts, state))
    }
    fn __repr__(&self) -> String {
        format!(
            "Policy(kind={:?}, segments={})",
            self.kind(),
            self.rewards.as_ref().map_or(0, |r| r.len())
        )
    }
}

/// A policy from its file and rewards; a SWIRL policy loaded without its
/// rewards gets an error that says what to pass.
fn policy_with(
    file: PolicyFile,
    rewards: Option<Arc<LearnedRewards>>,
    segmentation: Option<Segmentation>,
    obs_dim: Option<usize>,
) -> PyResult<PyPolicy> {
    if let (PolicyFile::Q(m), None) = (&file, &rewards)
        && m.segments > 0
    {
        return Err(value_error(format!(
            "rewards: the policy was learned with {} segments; pass rewards= (the Rewards it was learned with, e.g. Rewards.load(\"rewards.json\"))",
            m.segments
        )));
    }
    to_py(PyPolicy::new(file, rewards, segmentation, obs_dim))
}

// ---------------------------------------------------------------- training

/// Shared slot for the Python error that stopped a bridged environment.
type ErrSlot = Arc<Mutex<Option<PyErr>>>;

/// A Gymnasium environment (Box observations, Discrete actions) stepped
/// from Rust through Python.
struct PyEnv {
    env: Py<PyAny>,
    obs_dim: usize,
    n_actions: usize,
    bounds: Vec<(f64, f64)>,
    max_steps: usize,
    obs: Vec<f64>,
    success: bool,
    /// How success is read: `None` for `info["is_success"]`, else an info
    /// key (str) or a callable `(obs, reward, terminated, truncated, info)`.
    success_fn: Option<Py<PyAny>>,
    err: ErrSlot,
}

impl PyEnv {
    fn fail(&self, e: PyErr) -> ! {
        *self.err.lock().unwrap() = Some(e);
        std::panic::resume_unwind(Box::new(BridgeAbort))
    }

    fn read_obs(&mut self, obs: &Bound<'_, PyAny>) -> PyResult<()> {
        self.obs.clear();
        // Casts, not extractions: a failed cast raises no Python exception.
        if let Ok(a) = obs.cast::<PyArray1<f64>>() {
            self.obs.extend(a.readonly().as_array().iter().copied());
        } else if let Ok(a) = obs.cast::<PyArray1<f32>>() {
            self.obs
                .extend(a.readonly().as_array().iter().map(|&v| v as f64));
        } else {
            let v: Vec<f64> = obs.extract()?;
            self.obs.extend(v);
        }
        if self.obs.len() != self.obs_dim {
            return Err(PyValueError::new_err(format!(
                "the environment returned an observation of {} values, its observation space has {}",
                self.obs.len(),
                self.obs_dim
            )));
        }
        if let Some(i) = self.obs.iter().position(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "the environment returned a non-finite observation (component {i} is {})",
                self.obs[i]
            )));
        }
        Ok(())
    }

    fn reset_py(&mut self, seed: Option<u64>) -> PyResult<()> {
        Python::attach(|py| {
            let kw = pyo3::types::PyDict::new(py);
            kw.set_item("seed", seed)?;
            let out = self.env.bind(py).call_method("reset", (), Some(&kw))?;
            let obs = out.get_item(0)?;
            self.read_obs(&obs)?;
            self.success = false;
            Ok(())
        })
    }

    fn step_py(&mut self, action: usize) -> PyResult<StepOutcome> {
        Python::attach(|py| {
            let out = self.env.bind(py).call_method1("step", (action,))?;
            let (obs, reward, terminated, truncated, info): (
                Bound<'_, PyAny>,
                f64,
                bool,
                bool,
                Bound<'_, PyAny>,
            ) = out.extract()?;
            self.read_obs(&obs)?;
            if !reward.is_finite() {
                return Err(PyValueError::new_err(format!(
                    "the environment returned a non-finite reward ({reward})"
                )));
            }
            self.success = match &self.success_fn {
                Some(f) if !f.bind(py).is_instance_of::<pyo3::types::PyString>() => f
                    .bind(py)
                    .call1((&obs, reward, terminated, truncated, &info))?
                    .is_truthy()?,
                key => {
                    let key: String = match key {
                        Some(k) => k.bind(py).extract()?,
                        None => "is_success".into(),
                    };
                    let flag = match info.cast::<pyo3::types::PyDict>() {
                        Ok(d) => d.get_item(&key)?,
                        Err(_) => None,
                    };
                    match flag {
                        Some(v) => v.is_truthy()?,
                        None if self.success_fn.is_none() => {
                            return Err(PyValueError::new_err(
                                "success: the environment's info has no \"is_success\"; pass success= (the info key that tells success, or a callable success(obs, reward, terminated, truncated, info) -> bool)",
                            ));
                        }
                        None => {
                            return Err(PyValueError::new_err(format!(
                                "success: the environment's info has no {key:?}"
                            )));
                        }
                    }
                }
            };
            Ok(StepOutcome {
                reward,
                terminated,
                truncated,
            })
        })
    }
}

impl Env for PyEnv {
    fn name(&self) -> &str {
        "gymnasium"
    }
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    fn n_actions(&self) -> usize {
        self.n_actions
    }
    fn obs_bounds(&self) -> Vec<(f64, f64)> {
        self.bounds.clone()
    }
    fn obs_names(&self) -> Vec<String> {
        (0..self.obs_dim).map(|j| format!("x{j}")).collect()
    }
    fn state_names(&self) -> Vec<String> {
        self.obs_names()
    }
    fn reset(&mut self, seed: Option<u64>) -> &[f64] {
        if let Err(e) = self.reset_py(seed) {
            self.fail(e)
        }
        &self.obs
    }
    fn step(&mut self, action: usize) -> StepOutcome {
        match self.step_py(action) {
            Ok(o) => o,
            Err(e) => self.fail(e),
        }
    }
    fn observation(&self) -> &[f64] {
        &self.obs
    }
    fn state(&self) -> &[f64] {
        &self.obs
    }
    fn set_state(&mut self, _state: &[f64]) -> swirl_core::Result<()> {
        Err(swirl_core::Error::Invalid(
            "a Gymnasium environment cannot be put into a given state".into(),
        ))
    }
    fn success(&self) -> bool {
        self.success
    }
    fn max_steps(&self) -> usize {
        self.max_steps
    }
    fn clone_box(&self) -> Box<dyn Env> {
        let copy = Python::attach(|py| -> PyResult<Py<PyAny>> {
            let copy = py.import("copy")?.getattr("deepcopy")?;
            Ok(copy.call1((self.env.bind(py),))?.unbind())
        });
        match copy {
            Ok(env) => Box::new(PyEnv {
                env,
                obs_dim: self.obs_dim,
                n_actions: self.n_actions,
                bounds: self.bounds.clone(),
                max_steps: self.max_steps,
                obs: self.obs.clone(),
                success: self.success,
                success_fn: Python::attach(|py| self.success_fn.as_ref().map(|f| f.clone_ref(py))),
                err: self.err.clone(),
            }),
            Err(e) => self.fail(e),
        }
    }
}

/// What `train` was asked to do (shared by native and bridged environments).
struct TrainArgs {
    method: String,
    steps: u64,
    seed: u64,
    eval_every: Option<u64>,
    eval_episodes: usize,
    params: Value,
    preset: Option<String>,
    reward_learner: Option<String>,
    demos: Vec<Trajectory>,
    rewards: Option<Arc<LearnedRewards>>,
}

struct TrainOut {
    file: PolicyFile,
    curve: LearningCurve,
    rewards: Option<Arc<LearnedRewards>>,
    segmentation: Option<Segmentation>,
    obs_dim: usize,
}

/// `swirl train`'s logic, without its files: Phase III on `env` (and Phases
/// I and II first for `swirl` without rewards).
fn train_on(
    env: &mut dyn Env,
    config: Option<&DomainConfig>,
    domain: &str,
    a: TrainArgs,
) -> Res<TrainOut> {
    let budget = TrainBudget {
        steps: a.steps,
        eval_every: a
            .eval_every
            .unwrap_or_else(|| TrainBudget::paper(a.steps).eval_every),
        eval_episodes: a.eval_episodes,
    };
    budget.validate()?;
    if !matches!(a.method.as_str(), "swirl" | "q" | "svm") {
        return Err(format!("method must be swirl, q or svm, not `{}`", a.method).into());
    }
    if a.reward_learner.is_some() && (a.method != "swirl" || a.rewards.is_some()) {
        return Err(
            "reward_learner applies only to method=\"swirl\" without rewards (when Phase II runs here)"
                .into(),
        );
    }
    let preset = match config {
        Some(_) => Preset::choose(a.preset.as_deref(), domain)?,
        None => match a.preset.as_deref() {
            Some(p) => Preset::load(p)?,
            None => Preset::paper(),
        },
    };
    let demo_refs = as_dyn(&a.demos);
    let obs_dim = env.obs_dim();
    match a.method.as_str() {
        "swirl" | "q" => {
            let mut train_demos = a.demos.clone();
            let mut segmentation = None;
            let rewards: Option<Arc<LearnedRewards>> = if a.method == "swirl" {
                match &a.rewards {
                    Some(r) => Some(r.clone()),
                    None => {
                        if a.demos.is_empty() {
                            return Err("method=\"swirl\" needs demos (Phases I and II run on them) or rewards (the output of learn_rewards); use method=\"q\" for plain Q-learning".into());
                        }
                        let (d, s, r) = phases_one_two(
                            config,
                            domain,
                            &preset,
                            a.reward_learner.as_deref(),
                            &a.demos,
                            &env.obs_names(),
                        )?;
                        train_demos = d;
                        segmentation = Some(s);
                        Some(Arc::new(r))
                    }
                }
            } else {
                if a.rewards.is_some() {
                    return Err("method=\"q\" learns on the true reward; drop rewards or use method=\"swirl\"".into());
                }
                None
            };
            if let Some(r) = &rewards
                && r.dim() != obs_dim
            {
                return Err(format!(
                    "the rewards are over {} features but the environment observes {obs_dim}",
                    r.dim()
                )
                .into());
            }
            let base = preset.q_params(env.n_discrete_states().is_some());
            let params: QParams = merged(&base, &a.params, "Q-learning parameters")?;
            let train_refs = as_dyn(&train_demos);
            let task = PolicyTask {
                demos: &train_refs,
                rewards: rewards.clone().map(|r| r as Arc<dyn RewardSeq>),
                budget,
                seed: a.seed,
            };
            let (pol, curve) = QLearner::new(params).learn_q(env, &task)?;
            Ok(TrainOut {
                file: PolicyFile::Q(pol.model().clone()),
                curve,
                rewards,
                segmentation,
                obs_dim,
            })
        }
        "svm" => {
            if a.demos.is_empty() {
                return Err("method=\"svm\" needs demos (demonstrations with actions)".into());
            }
            let params: SvmParams = merged(&preset.svm, &a.params, "SVM parameters")?;
            let task = PolicyTask {
                demos: &demo_refs,
                rewards: None,
                budget,
                seed: a.seed,
            };
            let (fit, curve) = SvmLearner::new(params).learn_svm(env, &task)?;
            Ok(TrainOut {
                file: PolicyFile::Svm(fit.policy),
                curve,
                rewards: None,
                segmentation: None,
                obs_dim,
            })
        }
        other => unreachable!("method `{other}` checked above"),
    }
}

/// Phases I and II as `swirl train` runs them (`swirl_lab::phases`).
fn phases_one_two(
    config: Option<&DomainConfig>,
    domain: &str,
    preset: &Preset,
    reward_learner: Option<&str>,
    demos: &[Trajectory],
    obs: &[String],
) -> Res<(Vec<Trajectory>, Segmentation, LearnedRewards)> {
    use swirl_lab::phases::{self, ChoiceError};
    let model = match config {
        Some(c) => c.build_model()?,
        None => None,
    };
    let learner =
        phases::choose_reward_learner(reward_learner, model.is_some()).map_err(|e| match e {
            ChoiceError::Unknown(s) => {
                format!("reward_learner must be maxent or quadratic, not `{s}`")
            }
            ChoiceError::NoModel => format!(
                "`{domain}` has no dynamics model for MaxEnt-IRL; use reward_learner=\"quadratic\""
            ),
        })?;
    // A bridged environment names its features x0..; demonstrations given
    // as arrays have those names too unless columns were passed, so only a
    // built-in domain's demonstrations are projected.
    let observed = config.map(|_| obs);
    let out = phases::phases_one_two(preset, demos, observed, model.as_deref(), learner)?;
    Ok((out.demos, out.segmentation, out.rewards))
}

/// Phase III on a built-in domain (stepped in Rust) or on a Gymnasium
/// environment (stepped through Python).
#[pyfunction]
#[pyo3(signature = (env, method, steps, seed, eval_every=None, eval_episodes=10, set=None, params_json=None, preset=None, reward_learner=None, rewards=None, demos=None, actions=None, columns=None, sources=None, obs_bounds=None, max_steps=None, success=None))]
#[allow(clippy::too_many_arguments)]
fn train(
    py: Python<'_>,
    env: Bound<'_, PyAny>,
    method: String,
    steps: u64,
    seed: u64,
    eval_every: Option<u64>,
    eval_episodes: usize,
    set: Option<Vec<(String, String)>>,
    params_json: Option<&str>,
    preset: Option<String>,
    reward_learner: Option<String>,
    rewards: Option<&PyRewards>,
    demos: Option<Vec<PyReadonlyArrayDyn<'_, f64>>>,
    actions: Option<Vec<Option<Vec<usize>>>>,
    columns: Option<Vec<String>>,
    sources: Option<Vec<String>>,
    obs_bounds: Option<Vec<(f64, f64)>>,
    max_steps: Option<usize>,
    success: Option<Py<PyAny>>,
) -> PyResult<(PyPolicy, PyCurve)> {
    let params = to_py(parse_overrides(params_json))?;
    let demos = match demos {
        Some(d) if !d.is_empty() => to_py(demos_from(&d, columns, sources, actions))?,
        _ => vec![],
    };
    let args = TrainArgs {
        method,
        steps,
        seed,
        eval_every,
        eval_episodes,
        params,
        preset,
        reward_learner,
        demos,
        rewards: rewards.map(|r| r.inner.clone()),
    };
    let out = if let Ok(domain) = env.extract::<String>() {
        let set = set.unwrap_or_default();
        run_detached(py, None, move || {
            let config = domain_config(&domain, &set)?;
            let mut e = config.build_env()?;
            train_on(e.as_mut(), Some(&config), &domain, args)
        })?
    } else {
        if set.is_some() {
            return Err(value_error("set applies to built-in domains only"));
        }
        let (obs_dim, n_actions, bounds, max_steps) = gym_spaces(&env, obs_bounds, max_steps)?;
        let err: ErrSlot = Arc::new(Mutex::new(None));
        let mut e = PyEnv {
            env: env.clone().unbind(),
            obs_dim,
            n_actions,
            bounds,
            max_steps,
            obs: vec![0.0; obs_dim],
            success: false,
            success_fn: success,
            err: err.clone(),
        };
        run_detached(py, Some(&err), move || {
            train_on(&mut e, None, "gymnasium", args)
        })?
    };
    let policy = to_py(PyPolicy::new(
        out.file,
        out.rewards,
        out.segmentation,
        Some(out.obs_dim),
    ))?;
    Ok((policy, PyCurve { inner: out.curve }))
}

/// Observation dimension, number of actions, observation bounds and step limit.
type GymSpaces = (usize, usize, Vec<(f64, f64)>, usize);

/// Observation dimension, actions, bounds and step limit of a Gymnasium env.
fn gym_spaces(
    env: &Bound<'_, PyAny>,
    obs_bounds: Option<Vec<(f64, f64)>>,
    max_steps: Option<usize>,
) -> PyResult<GymSpaces> {
    let py = env.py();
    let np = py.import("numpy")?;
    let obs_space = env.getattr("observation_space")?;
    let act_space = env.getattr("action_space")?;
    let shape: Vec<usize> = obs_space.getattr("shape")?.extract()?;
    if shape.len() != 1 {
        return Err(value_error(format!(
            "the observation space must be a 1-D Box, got shape {shape:?}"
        )));
    }
    let n: usize = act_space
        .getattr("n")
        .and_then(|n| n.extract())
        .map_err(|_| value_error("the action space must be Discrete"))?;
    let start: i64 = act_space
        .getattr("start")
        .and_then(|s| s.extract())
        .unwrap_or(0);
    if start != 0 {
        return Err(value_error(format!(
            "the Discrete action space must start at 0, got start={start}"
        )));
    }
    let bounds = match obs_bounds {
        Some(b) => b,
        None => {
            let f64t = np.getattr("float64")?;
            let lo = obs_space.getattr("low")?.call_method1("astype", (&f64t,))?;
            let hi = obs_space
                .getattr("high")?
                .call_method1("astype", (&f64t,))?;
            let lo: Vec<f64> = lo.call_method0("tolist")?.extract()?;
            let hi: Vec<f64> = hi.call_method0("tolist")?.extract()?;
            lo.into_iter().zip(hi).collect()
        }
    };
    if bounds.len() != shape[0] {
        return Err(value_error(format!(
            "{} observation bounds for an observation of {} values",
            bounds.len(),
            shape[0]
        )));
    }
    let max_steps = match max_steps {
        Some(m) => m,
        None => {
            let spec = env.getattr("spec")?;
            let m: Option<usize> = if spec.is_none() {
                None
            } else {
                spec.getattr("max_episode_steps")?.extract()?
            };
            m.ok_or_else(|| {
                value_error(
                    "the environment has no step limit (spec.max_episode_steps): pass max_steps",
                )
            })?
        }
    };
    Ok((shape[0], n, bounds, max_steps))
}

// ---------------------------------------------------------------- native environments

/// A built-in domain's environment with what `reset` and `step` were asked
/// since its last seeded reset: replaying that log on a new environment of
/// the same domain gives the same state, random streams included (the
/// domains are deterministic given their seed), which is how the
/// environment pickles.
struct Logged {
    env: Box<dyn Env>,
    /// The seed of the last seeded reset (`None`: never reset with a seed).
    seed: Option<u64>,
    /// Since then: `RESET` for an unseeded reset, else the action stepped.
    log: Vec<u32>,
    /// Whether the environment was ever reset (stepping before is an error).
    started: bool,
}

/// An unseeded reset in a [`Logged`] log.
const RESET: u32 = u32::MAX;

impl Logged {
    fn new(env: Box<dyn Env>) -> Logged {
        Logged {
            env,
            seed: None,
            log: Vec::new(),
            started: false,
        }
    }
    fn reset(&mut self, seed: Option<u64>) -> &[f64] {
        match seed {
            Some(s) => {
                self.seed = Some(s);
                self.log.clear();
            }
            None => self.log.push(RESET),
        }
        self.started = true;
        self.env.reset(seed)
    }
    fn step(&mut self, action: usize) -> PyResult<StepOutcome> {
        if !self.started {
            return Err(value_error(
                "step() before reset(): call reset() to start an episode",
            ));
        }
        let n = self.env.n_actions();
        if action >= n {
            return Err(value_error(format!(
                "action {action} out of range: the domain has {n} actions"
            )));
        }
        self.log.push(action as u32);
        Ok(self.env.step(action))
    }
    /// The environment after `seed` and `log`, replayed.
    fn replay(env: Box<dyn Env>, started: bool, seed: Option<u64>, log: &[u32]) -> Res<Logged> {
        let mut l = Logged::new(env);
        if seed.is_some() {
            l.reset(seed);
        }
        for &e in log {
            if e == RESET {
                l.reset(None);
            } else {
                l.step(e as usize).map_err(|e| e.to_string())?;
            }
        }
        l.started = started;
        Ok(l)
    }
}

/// A built-in domain stepped in Rust (the state behind `swirl.envs.make`).
#[pyclass(module = "swirl._swirl", name = "NativeEnv", frozen)]
struct NativeEnv {
    env: Mutex<Logged>,
    name: String,
    set: Vec<(String, String)>,
    obs_dim: usize,
    n_actions: usize,
    bounds: Vec<(f64, f64)>,
    names: Vec<String>,
    max_steps: usize,
}

impl NativeEnv {
    fn build(name: &str, set: Vec<(String, String)>) -> Res<(NativeEnv, DomainConfig)> {
        let config = domain_config(name, &set)?;
        let env = config.build_env()?;
        Ok((
            NativeEnv {
                name: name.to_string(),
                set,
                obs_dim: env.obs_dim(),
                n_actions: env.n_actions(),
                bounds: env.obs_bounds(),
                names: env.obs_names(),
                max_steps: env.max_steps(),
                env: Mutex::new(Logged::new(env)),
            },
            config,
        ))
    }
}

#[pymethods]
impl NativeEnv {
    #[new]
    #[pyo3(signature = (name, set=None))]
    fn new(name: &str, set: Option<Vec<(String, String)>>) -> PyResult<NativeEnv> {
        Ok(to_py(NativeEnv::build(name, set.unwrap_or_default()))?.0)
    }
    /// Pickling and copying: the domain, its parameters and the replay log.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (String, Vec<(String, String)>, bool, Option<u64>, Vec<u32>),
    )> {
        let e = self.env.lock().unwrap();
        Ok((
            py.get_type::<NativeEnv>().getattr("_restore")?,
            (
                self.name.clone(),
                self.set.clone(),
                e.started,
                e.seed,
                e.log.clone(),
            ),
        ))
    }
    #[staticmethod]
    fn _restore(
        py: Python<'_>,
        name: String,
        set: Vec<(String, String)>,
        started: bool,
        seed: Option<u64>,
        log: Vec<u32>,
    ) -> PyResult<NativeEnv> {
        run_detached(py, None, move || {
            let (mut n, config) = NativeEnv::build(&name, set)?;
            let env = config.build_env()?;
            n.env = Mutex::new(Logged::replay(env, started, seed, &log)?);
            Ok(n)
        })
    }
    /// Every built-in domain name.
    #[staticmethod]
    fn names() -> Vec<&'static str> {
        DomainConfig::names().to_vec()
    }
    /// Domain name.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }
    /// Observation dimension.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Number of discrete actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.n_actions
    }
    /// Lower and upper bound of every observation component.
    #[getter]
    fn obs_bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let lo: Vec<f64> = self.bounds.iter().map(|b| b.0).collect();
        let hi: Vec<f64> = self.bounds.iter().map(|b| b.1).collect();
        (lo.into_pyarray(py), hi.into_pyarray(py))
    }
    /// Names of the observation components.
    #[getter]
    fn obs_names(&self) -> Vec<String> {
        self.names.clone()
    }
    /// Names of the full state's components.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.env.lock().unwrap().env.state_names()
    }
    /// The episode step limit.
    #[getter]
    fn max_steps(&self) -> usize {
        self.max_steps
    }
    /// Start an episode (reseed with `seed`, else continue the stream).
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&self, py: Python<'py>, seed: Option<u64>) -> Bound<'py, PyArray1<f64>> {
        let mut e = self.env.lock().unwrap();
        e.reset(seed).to_vec().into_pyarray(py)
    }
    /// One step: `(obs, reward, terminated, truncated, success)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: usize,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, bool, bool, bool)> {
        let mut e = self.env.lock().unwrap();
        let out = e.step(action)?;
        Ok((
            e.env.observation().to_vec().into_pyarray(py),
            out.reward,
            out.terminated,
            out.truncated,
            e.env.success(),
        ))
    }
    /// The full simulator state.
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.env
            .lock()
            .unwrap()
            .env
            .state()
            .to_vec()
            .into_pyarray(py)
    }
    /// Steps `n` uniformly random actions (seeded), resetting at episode ends;
    /// returns the number of episodes finished. For benchmarks of the native
    /// step (it leaves the environment unstarted: reset it before stepping).
    fn random_steps(&self, py: Python<'_>, n: u64, seed: u64) -> u64 {
        let na = self.n_actions as u64;
        py.detach(|| {
            let mut l = self.env.lock().unwrap();
            let e = &mut l.env;
            let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
            let mut episodes = 0;
            e.reset(Some(seed));
            for _ in 0..n {
                // xorshift64*: a cheap, seeded action stream.
                s ^= s >> 12;
                s ^= s << 25;
                s ^= s >> 27;
                let a = (s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 33) % na;
                let out = e.step(a as usize);
                if out.terminated || out.truncated {
                    episodes += 1;
                    e.reset(None);
                }
            }
            l.started = false;
            l.seed = None;
            l.log.clear();
            episodes
        })
    }
}

/// `num` copies of a built-in domain stepped together in Rust
/// ([`swirl_envs::VecEnv`]: next-step autoreset, a replay log per copy,
/// which is how it pickles).
#[pyclass(module = "swirl._swirl", name = "NativeVecEnv", frozen)]
struct NativeVecEnv {
    inner: Mutex<VecEnv>,
    name: String,
    set: Vec<(String, String)>,
    /// The limit the caller gave (`None`: the domain's own).
    given_limit: Option<usize>,
    num: usize,
    obs_dim: usize,
}

/// What one vector step returns.
type VecStep<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

/// What a vector environment pickles as: the domain, its parameters, the
/// number of copies, the limit given and the [`VecSnapshot`] as JSON.
type VecPickle = (String, Vec<(String, String)>, usize, Option<usize>, String);

impl NativeVecEnv {
    fn wrap(
        name: &str,
        set: Vec<(String, String)>,
        num: usize,
        limit: Option<usize>,
        snapshot: Option<VecSnapshot>,
    ) -> Res<NativeVecEnv> {
        let config = domain_config(name, &set)?;
        let v = match snapshot {
            None => VecEnv::new(&config, num, limit)?,
            Some(s) => VecEnv::restore(&config, num, limit, s)?,
        };
        Ok(NativeVecEnv {
            name: name.to_string(),
            set,
            given_limit: limit,
            num,
            obs_dim: v.obs_dim(),
            inner: Mutex::new(v),
        })
    }
}

#[pymethods]
impl NativeVecEnv {
    #[new]
    #[pyo3(signature = (name, num, set=None, limit=None))]
    fn new(
        name: &str,
        num: usize,
        set: Option<Vec<(String, String)>>,
        limit: Option<usize>,
    ) -> PyResult<NativeVecEnv> {
        to_py(NativeVecEnv::wrap(
            name,
            set.unwrap_or_default(),
            num,
            limit,
            None,
        ))
    }
    /// Reset every copy, copy `i` with `seeds[i]` (`None`: continue its stream).
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seeds: Vec<Option<u64>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (n, d) = (self.num, self.obs_dim);
        let obs = py.detach(|| -> Res<Vec<f64>> {
            let mut obs = vec![0.0; n * d];
            self.inner.lock().unwrap().reset(&seeds, &mut obs)?;
            Ok(obs)
        });
        Ok(Array2::from_shape_vec((n, d), to_py(obs)?)
            .expect("num × obs_dim")
            .into_pyarray(py))
    }
    /// One step of every copy: `(obs, rewards, terminated, truncated,
    /// success)`. A copy whose episode ended at the last step is reset
    /// instead (next-step autoreset): reward 0, neither flag set.
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
    ) -> PyResult<VecStep<'py>> {
        let acts = actions.as_slice().map_err(value_error)?;
        if let Some(i) = acts.iter().position(|&a| a < 0) {
            return Err(value_error(format!(
                "actions[{i}] = {} out of range: actions are non-negative",
                acts[i]
            )));
        }
        let acts: Vec<usize> = acts.iter().map(|&a| a as usize).collect();
        let (n, d) = (self.num, self.obs_dim);
        let out = py.detach(|| -> Res<VecBuffers> {
            let mut v = self.inner.lock().unwrap();
            let mut buf = VecBuffers::for_env(&v);
            v.step(&acts, buf.out())?;
            Ok(buf)
        });
        let b = to_py(out)?;
        Ok((
            Array2::from_shape_vec((n, d), b.obs)
                .expect("num × obs_dim")
                .into_pyarray(py),
            b.reward.into_pyarray(py),
            b.terminated.into_pyarray(py),
            b.truncated.into_pyarray(py),
            b.success.into_pyarray(py),
        ))
    }
    /// Number of copies.
    #[getter]
    fn num_envs(&self) -> usize {
        self.num
    }
    /// Pickling and copying: the domain, its parameters and every copy's
    /// replay log (see [`VecPickle`]).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, VecPickle)> {
        let snap = self.inner.lock().unwrap().snapshot();
        Ok((
            py.get_type::<NativeVecEnv>().getattr("_restore")?,
            (
                self.name.clone(),
                self.set.clone(),
                self.num,
                self.given_limit,
                serde_json::to_string(&snap).map_err(value_error)?,
            ),
        ))
    }
    #[staticmethod]
    fn _restore(
        py: Python<'_>,
        name: String,
        set: Vec<(String, String)>,
        num: usize,
        limit: Option<usize>,
        snapshot: String,
    ) -> PyResult<NativeVecEnv> {
        run_detached(py, None, move || {
            let snap: VecSnapshot = serde_json::from_str(&snapshot)?;
            NativeVecEnv::wrap(&name, set, num, limit, Some(snap))
        })
    }
}

// ---------------------------------------------------------------- stage tracking

/// The augmented-state tracker of `swirl.wrappers.Swirl`: the stage `v` and
/// the learning reward, exactly as the Q-learner computes them.
#[pyclass(module = "swirl._swirl", name = "StageTracker")]
struct StageTracker {
    rewards: Arc<LearnedRewards>,
    shaping: bool,
    n_actions: usize,
    discount: f64,
    scale: f64,
    temperature: f64,
    normalize: bool,
    stage: Stage,
    phi: f64,
}

#[pymethods]
impl StageTracker {
    #[new]
    #[pyo3(signature = (rewards, mode, n_actions, discount=0.9, shaping_scale=0.5, shaping_temperature=1.0, shaping_normalize=true))]
    fn new(
        rewards: &PyRewards,
        mode: &str,
        n_actions: usize,
        discount: f64,
        shaping_scale: f64,
        shaping_temperature: f64,
        shaping_normalize: bool,
    ) -> PyResult<StageTracker> {
        let shaping = match mode {
            "shaping" => true,
            "replace" => false,
            m => {
                return Err(value_error(format!(
                    "mode must be \"shaping\" or \"replace\", not `{m}`"
                )));
            }
        };
        if n_actions == 0 {
            return Err(value_error("n_actions must be positive"));
        }
        // The Q-learner's own validation of the same numbers.
        let q = QParams {
            discount,
            shaping_scale,
            shaping_temperature,
            reward_mode: if shaping {
                RewardMode::Shaping
            } else {
                RewardMode::Replace
            },
            ..QParams::default()
        };
        q.validate().map_err(value_error)?;
        Ok(StageTracker {
            rewards: rewards.inner.clone(),
            shaping,
            n_actions,
            discount,
            scale: shaping_scale,
            temperature: shaping_temperature,
            normalize: shaping_normalize,
            stage: Stage::new(),
            phi: 0.0,
        })
    }
    /// Start an episode at observation `obs` (never tested against a region,
    /// as in learning); returns the stage vector.
    fn reset(&mut self, obs: PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
        let x = self.obs(&obs)?;
        self.stage = Stage::new();
        self.phi = if self.shaping {
            potential(
                &*self.rewards,
                x,
                self.stage,
                self.n_actions,
                self.scale,
                self.temperature,
                self.normalize,
            )
        } else {
            0.0
        };
        Ok(self.stage.indicator(self.rewards.len()))
    }
    /// After `action` led to `obs` with the true `reward`: the learning
    /// reward and the new stage vector.
    fn step(
        &mut self,
        obs: PyReadonlyArray1<'_, f64>,
        action: usize,
        reward: f64,
        terminated: bool,
    ) -> PyResult<(f64, Vec<f64>)> {
        let x = self.obs(&obs)?.to_vec();
        if action >= self.n_actions {
            return Err(value_error(format!(
                "action {action} out of range for {} actions",
                self.n_actions
            )));
        }
        let k = self.rewards.len();
        let r = if self.shaping {
            self.stage.observe(&*self.rewards, &x);
            let phi_next = if terminated {
                0.0
            } else {
                potential(
                    &*self.rewards,
                    &x,
                    self.stage,
                    self.n_actions,
                    self.scale,
                    self.temperature,
                    self.normalize,
                )
            };
            let r = reward + self.discount * phi_next - self.phi;
            self.phi = phi_next;
            r
        } else {
            let seg = self.stage.segment(k);
            let r = self.rewards.reward(seg, &x, action);
            self.stage.observe(&*self.rewards, &x);
            r
        };
        Ok((r, self.stage.indicator(k)))
    }
    /// Number of sub-goals reached in this episode.
    #[getter]
    fn reached(&self) -> usize {
        self.stage.reached()
    }
    /// Pickling and copying: the settings, the stage and the potential.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (
            PyRewards,
            &'static str,
            usize,
            f64,
            f64,
            f64,
            bool,
            usize,
            f64,
        ),
    )> {
        Ok((
            py.get_type::<StageTracker>().getattr("_restore")?,
            (
                PyRewards {
                    inner: self.rewards.clone(),
                },
                if self.shaping { "shaping" } else { "replace" },
                self.n_actions,
                self.discount,
                self.scale,
                self.temperature,
                self.normalize,
                self.stage.reached(),
                self.phi,
            ),
        ))
    }
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    fn _restore(
        rewards: &PyRewards,
        mode: &str,
        n_actions: usize,
        discount: f64,
        shaping_scale: f64,
        shaping_temperature: f64,
        shaping_normalize: bool,
        reached: usize,
        phi: f64,
    ) -> PyResult<StageTracker> {
        let mut t = StageTracker::new(
            rewards,
            mode,
            n_actions,
            discount,
            shaping_scale,
            shaping_temperature,
            shaping_normalize,
        )?;
        if reached > t.rewards.len() {
            return Err(value_error(format!(
                "a stage of {reached} for {} segments",
                t.rewards.len()
            )));
        }
        // Each region's centre lies in it: observing them in order puts
        // the stage at `reached`, as observations inside the regions would.
        let r = t.rewards.clone();
        for s in &r.segments()[..reached] {
            t.stage.observe(&*r, s.region.center());
        }
        t.phi = phi;
        Ok(t)
    }
    /// Number of segments `k` (the length of the stage vector).
    #[getter]
    fn segments(&self) -> usize {
        self.rewards.len()
    }
}

impl StageTracker {
    fn obs<'a>(&self, obs: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
        let x = obs.as_slice().map_err(value_error)?;
        if x.len() != self.rewards.dim() {
            return Err(value_error(format!(
                "an observation of dimension {} for rewards of dimension {}",
                x.len(),
                self.rewards.dim()
            )));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(value_error(format!(
                "observation component {i} is not finite ({})",
                x[i]
            )));
        }
        Ok(x)
    }
}

/// Demonstrations generated by a domain's own demonstrator: a list of
/// `(states, actions or None)` with the domain's column names.
#[pyfunction]
#[pyo3(signature = (domain, n, seed, set=None))]
#[allow(clippy::type_complexity)]
fn demonstrate<'py>(
    py: Python<'py>,
    domain: String,
    n: usize,
    seed: u64,
    set: Option<Vec<(String, String)>>,
) -> PyResult<(
    Vec<(
        Bound<'py, PyArray2<f64>>,
        Option<Bound<'py, PyArray1<usize>>>,
    )>,
    Vec<String>,
)> {
    let set = set.unwrap_or_default();
    let demos = run_detached(py, None, move || {
        Ok(domain_config(&domain, &set)?.demonstrate(n, seed)?)
    })?;
    let cols = demos
        .first()
        .map(|d| d.column_names().to_vec())
        .unwrap_or_default();
    let out = demos
        .iter()
        .map(|d| {
            let a = Array2::from_shape_vec((d.len(), d.dim()), d.data().to_vec())
                .expect("a trajectory is len × dim");
            (
                a.into_pyarray(py),
                d.actions().map(|x| x.to_vec().into_pyarray(py)),
            )
        })
        .collect();
    Ok((out, cols))
}

/// Demonstrations read from files by the CLI's readers (CSV, JSON, RON,
/// `.npy`, `.npz`, LeRobot Parquet; a directory stands for its files):
/// a list of `(states, actions or None)`, the column names and the sources.
#[pyfunction]
#[pyo3(signature = (paths, column=None))]
#[allow(clippy::type_complexity)]
fn read_demos<'py>(
    py: Python<'py>,
    paths: Vec<String>,
    column: Option<String>,
) -> PyResult<(
    Vec<(
        Bound<'py, PyArray2<f64>>,
        Option<Bound<'py, PyArray1<usize>>>,
    )>,
    Vec<String>,
    Vec<String>,
)> {
    let demos = run_detached(py, None, move || {
        let paths: Vec<std::path::PathBuf> = paths.iter().map(std::path::PathBuf::from).collect();
        let options = match column {
            Some(c) => swirl_core::io::ReadOptions::default().with_column(c),
            None => swirl_core::io::ReadOptions::default(),
        };
        let demos = swirl_core::io::read_demos_with(&paths, &options)?;
        swirl_core::io::check_same_columns(&demos)?;
        Ok(demos)
    })?;
    let cols = demos
        .first()
        .map(|d| d.column_names().to_vec())
        .unwrap_or_default();
    let sources = demos.iter().map(|d| d.source().to_string()).collect();
    let out = demos
        .iter()
        .map(|d| {
            let a = Array2::from_shape_vec((d.len(), d.dim()), d.data().to_vec())
                .expect("a trajectory is len × dim");
            (
                a.into_pyarray(py),
                d.actions().map(|x| x.to_vec().into_pyarray(py)),
            )
        })
        .collect();
    Ok((out, cols, sources))
}

/// Steps a Gymnasium environment `n` times from Rust through the bridge
/// `train` uses, with seeded uniformly random actions, resetting at episode
/// ends; returns the number of episodes finished. For measuring the
/// bridge's per-step cost against a Python loop and the native domains.
#[pyfunction]
#[pyo3(signature = (env, n, seed, max_steps=None))]
fn bridge_random_steps(
    py: Python<'_>,
    env: Bound<'_, PyAny>,
    n: u64,
    seed: u64,
    max_steps: Option<usize>,
) -> PyResult<u64> {
    let (obs_dim, n_actions, bounds, max_steps) = gym_spaces(&env, None, max_steps)?;
    let err: ErrSlot = Arc::new(Mutex::new(None));
    let mut e = PyEnv {
        env: env.clone().unbind(),
        obs_dim,
        n_actions,
        bounds,
        max_steps,
        obs: vec![0.0; obs_dim],
        success: false,
        success_fn: None,
        err: err.clone(),
    };
    let na = n_actions as u64;
    run_detached(py, Some(&err), move || {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut episodes = 0;
        e.reset(Some(seed));
        for _ in 0..n {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            let a = (s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 33) % na;
            let out = e.step(a as usize);
            if out.terminated || out.truncated {
                episodes += 1;
                e.reset(None);
            }
        }
        Ok(episodes)
    })
}

/// The native module.
#[pymodule]
fn _swirl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(segment, m)?)?;
    m.add_function(wrap_pyfunction!(segment_params_json, m)?)?;
    m.add_function(wrap_pyfunction!(learn_rewards, m)?)?;
    m.add_function(wrap_pyfunction!(train, m)?)?;
    m.add_function(wrap_pyfunction!(demonstrate, m)?)?;
    m.add_function(wrap_pyfunction!(read_demos, m)?)?;
    m.add_function(wrap_pyfunction!(bridge_random_steps, m)?)?;
    m.add_class::<PyRegion>()?;
    m.add_class::<PySegmentation>()?;
    m.add_class::<PyRewards>()?;
    m.add_class::<PyCurve>()?;
    m.add_class::<PyPolicy>()?;
    m.add_class::<NativeEnv>()?;
    m.add_class::<NativeVecEnv>()?;
    m.add_class::<StageTracker>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
