//! `nanoservo._native`: the Python bindings of the nanoservo library (the package's public
//! API is `python/nanoservo/__init__.py`, which wraps these).
//!
//! Every call that runs the library releases the GIL and catches a panic (a bug) as a
//! `RuntimeError`; the library's errors are `nanoservo.NanoservoError` (a `ValueError`) with
//! the library's message, a refused setting named by the keyword that sets it.
//!
//! Results that the CLI prints with `--json` come back as that JSON text (the library's
//! builders in `nanoservo::front::json`), which the Python side parses: the same fields and figures.
//!
//! Built only with the `python` feature (maturin turns it on), so that the workspace builds
//! and tests on machines without Python.
#![cfg(feature = "python")]

use nanoservo::analysis::{EnsemblePlan as Plan, SampleOutcome};
use nanoservo::control::{
    ControllerKind, DesignSource, NO_SOURCE, Params as LibParams, SensingMode, Setup,
};
use nanoservo::front::{Design, DesignRequest, EnsembleRequest, TrackSetup, json};
use nanoservo::ident::{
    self, Chirp, DEFAULT_ITERATIONS, DelaySpec, Estimator, HysteresisCycle, HysteresisSettings,
    Record, Sweep,
};
use nanoservo::learn::{LearnKind, LearnSpec};
use nanoservo::model::{HysteresisFile, ModelFile};
use nanoservo::sim::Shape;
use nanoservo::stage::StageConfig;
use nanoservo::stage::twin::{self, Datasheet};
use nanoservo::{Error, Setting};
use numpy::ndarray::Array2;
use numpy::{Complex64, IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::panic::AssertUnwindSafe;
use std::path::PathBuf;

pyo3::create_exception!(
    nanoservo,
    NanoservoError,
    PyValueError,
    "An error of the nanoservo library: bad input (a value, a file, a record) or a run that \
     cannot complete, with the library's message."
);

/// The keyword of the Python API that sets `s`, where one does.
fn keyword(s: Setting) -> Option<&'static str> {
    Some(match s {
        Setting::Controller => "controller",
        Setting::ReferenceFrequency => "freq_hz",
        Setting::EnsembleFrequencies => "freqs_hz",
        Setting::ReferenceAmplitude => "amplitude_um",
        Setting::Mode1Shift => "mode1_shift_pct",
        Setting::Sensing => "sensing",
        Setting::DesignModel => "design_model",
        Setting::Hysteresis => "hysteresis",
        Setting::ModelPoles => "poles",
        Setting::ModelZeros => "zeros",
        Setting::BandLow => "fmin_hz",
        Setting::BandHigh => "fmax_hz",
        Setting::Duration => "duration_s",
        Setting::ExcitationAmplitude => "amplitude_v",
        Setting::EnsembleSamples => "samples",
        Setting::EnsembleSpread => "spread",
        Setting::EnsembleExtraDelay => "extra_delay_pct",
        Setting::LearnIterations => "iterations",
        Setting::LearnGain => "learn_gain",
        Setting::QBandwidth => "q_bandwidth_hz",
        Setting::LearnPeriod => "freq_hz",
        Setting::AmpGain => "amp_gain_v_per_v",
        Setting::AmpRange => "amp_range_v",
        Setting::SensorSensitivity => "sensor_v_per_um",
        Setting::SensorNoise => "sensor_noise_nm",
        Setting::Bias => "bias_v",
        Setting::DacBits => "dac_bits",
        Setting::DacRange => "dac_range_v",
        Setting::AdcBits => "adc_bits",
        Setting::AdcRange => "adc_range_v",
        Setting::LoopDelay => "loop_delay_samples",
        _ => return None,
    })
}

/// The library's error as a `NanoservoError`.
fn lib_err(e: Error) -> PyErr {
    let msg = match &e {
        Error::Argument {
            setting,
            value,
            reason,
        } => match keyword(*setting) {
            Some(k) => format!("invalid {k} {value} ({setting}): {reason}"),
            None => e.to_string(),
        },
        _ => e.to_string(),
    };
    NanoservoError::new_err(msg)
}

/// A refused keyword value of the bindings' own.
fn bad(keyword: &str, value: impl std::fmt::Display, reason: &str) -> PyErr {
    NanoservoError::new_err(format!("invalid {keyword} {value}: {reason}"))
}

/// Run `f` without the GIL; a panic (a bug) becomes a `RuntimeError` instead of crossing into
/// Python.
fn detached<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> nanoservo::Result<T> + Send,
) -> PyResult<T> {
    match py.detach(|| std::panic::catch_unwind(AssertUnwindSafe(f))) {
        Ok(r) => r.map_err(lib_err),
        Err(p) => {
            let what = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "nanoservo internal error (a bug; please report it with the call): {what}"
            )))
        }
    }
}

/// One of `all` by its library name.
fn by_name<T: Copy>(
    keyword: &str,
    value: &str,
    all: &[T],
    name: fn(T) -> &'static str,
) -> PyResult<T> {
    all.iter()
        .copied()
        .find(|&v| name(v) == value)
        .ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|&v| name(v)).collect();
            bad(
                keyword,
                format!("`{value}`"),
                &format!("expected one of {}", names.join(", ")),
            )
        })
}

/// A count from Python (refusing a negative one by name).
fn count(keyword: &str, v: i64) -> PyResult<usize> {
    usize::try_from(v).map_err(|_| bad(keyword, v, "must be a non-negative integer"))
}

/// A model order: an integer, or `None`/`"auto"` (found from the data).
fn order(keyword: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let Some(v) = v else { return Ok(None) };
    if v.extract::<String>().is_ok_and(|s| s == "auto") {
        return Ok(None);
    }
    match v.extract::<i64>() {
        Ok(n) => count(keyword, n).map(Some),
        Err(_) => Err(bad(
            keyword,
            v.repr()?,
            "must be a non-negative integer, None or \"auto\"",
        )),
    }
}

fn array(keyword: &str, a: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    a.as_slice()
        .map(<[f64]>::to_vec)
        .map_err(|_| bad(keyword, "(array)", "must be a contiguous float64 array"))
}

/// A virtual stage (the library's `StageConfig`, validated) and the name outputs give it.
#[pyclass(module = "nanoservo", name = "Stage", frozen)]
#[derive(Clone)]
struct Stage {
    config: StageConfig,
    name: String,
    /// What makes a built twin less trustworthy (empty for a stage file).
    warnings: Vec<String>,
}

#[pymethods]
impl Stage {
    /// The embedded reference stage.
    #[staticmethod]
    fn reference() -> Self {
        Self {
            config: StageConfig::reference(),
            name: "the reference stage".into(),
            warnings: Vec::new(),
        }
    }

    /// A stage file (TOML, the format of `data/reference_stage.toml`).
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let config = detached(py, || StageConfig::from_file(&path))?;
        Ok(Self {
            config,
            name: path.display().to_string(),
            warnings: Vec::new(),
        })
    }

    /// A stage from TOML text; `name` names it in errors and outputs.
    #[staticmethod]
    #[pyo3(signature = (text, name = "a stage given as text".to_string()))]
    fn from_toml(py: Python<'_>, text: String, name: String) -> PyResult<Self> {
        let config = detached(py, || StageConfig::from_toml_str(&text, &name))?;
        Ok(Self {
            config,
            name,
            warnings: Vec::new(),
        })
    }

    /// A digital twin from an identified model and Bouc-Wen element (objects or files) and
    /// the datasheet numbers the records cannot separate.
    #[staticmethod]
    #[pyo3(signature = (model, hysteresis, *, amp_gain_v_per_v = None, amp_range_v = None,
        sensor_v_per_um = None, sensor_noise_nm = None, bias_v = None, dac_bits = None,
        dac_range_v = None, adc_bits = None, adc_range_v = None, loop_delay_samples = None))]
    #[allow(clippy::too_many_arguments)]
    fn build(
        py: Python<'_>,
        model: &Bound<'_, PyAny>,
        hysteresis: &Bound<'_, PyAny>,
        amp_gain_v_per_v: Option<f64>,
        amp_range_v: Option<(f64, f64)>,
        sensor_v_per_um: Option<f64>,
        sensor_noise_nm: Option<f64>,
        bias_v: Option<f64>,
        dac_bits: Option<u32>,
        dac_range_v: Option<(f64, f64)>,
        adc_bits: Option<u32>,
        adc_range_v: Option<(f64, f64)>,
        loop_delay_samples: Option<u32>,
    ) -> PyResult<Self> {
        let (model, model_name) = model_file(py, model)?;
        let (element, element_name) = hysteresis_file(py, hysteresis)?;
        let datasheet = Datasheet {
            amp_gain_v_per_v,
            amp_range_v,
            sensor_v_per_um,
            sensor_noise_nm,
            bias_v,
            dac_bits,
            dac_range_v,
            adc_bits,
            adc_range_v,
            loop_delay_samples,
        };
        build_twin(py, &model, &model_name, &element, &element_name, &datasheet)
    }

    /// The stage as TOML (the stage file format).
    fn to_toml(&self) -> PyResult<String> {
        toml_text(&self.config)
    }

    /// Its name in outputs: "the reference stage" or the file it came from.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// What makes a built twin less trustworthy (empty for a stage file).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// Loop rate (Hz).
    #[getter]
    fn sample_rate_hz(&self) -> f64 {
        self.config.timing.sample_rate_hz
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.config == other.config && self.name == other.name
    }

    fn __repr__(&self) -> String {
        format!("nanoservo.Stage({:?})", self.name)
    }

    /// Pickled as its TOML (exact: shortest round-trip numbers) and name.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String, String))> {
        let s = slf.get();
        Ok((
            slf.get_type().getattr("from_toml")?,
            (s.to_toml()?, s.name.clone()),
        ))
    }
}

fn toml_text(v: &StageConfig) -> PyResult<String> {
    toml::to_string(v).map_err(|e| PyRuntimeError::new_err(format!("cannot write TOML: {e}")))
}

/// The twin of `model` and `element` with the datasheet `ds` (`nanoservo stage build`), named
/// after them.
fn build_twin(
    py: Python<'_>,
    model: &ModelFile,
    model_name: &str,
    element: &HysteresisFile,
    element_name: &str,
    ds: &Datasheet,
) -> PyResult<Stage> {
    let twin = detached(py, || {
        twin::build(model, model_name, element, element_name, ds)
    })?;
    Ok(Stage {
        config: twin.stage,
        name: format!("the twin of {model_name} and {element_name}"),
        warnings: twin.warnings,
    })
}

/// Controller parameters (the library's `Params`, validated).
#[pyclass(module = "nanoservo", name = "Params", frozen)]
#[derive(Clone)]
struct Params {
    params: LibParams,
}

#[pymethods]
impl Params {
    /// The paper's parameters.
    #[staticmethod]
    fn paper() -> Self {
        Self {
            params: LibParams::paper(),
        }
    }

    /// A parameter file (TOML, the format of `data/default_parameters.toml`, e.g. written by
    /// `nanoservo tune`).
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let params = detached(py, || LibParams::from_file(&path))?;
        Ok(Self { params })
    }

    /// Parameters from TOML text; `name` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, name = "parameters given as text".to_string()))]
    fn from_toml(py: Python<'_>, text: String, name: String) -> PyResult<Self> {
        let params = detached(py, || LibParams::from_toml_str(&text, &name))?;
        Ok(Self { params })
    }

    /// The parameters as TOML.
    fn to_toml(&self) -> String {
        self.params.to_toml()
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.params == other.params
    }

    fn __repr__(&self) -> String {
        "nanoservo.Params(...)".into()
    }

    /// Pickled as its TOML.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((slf.get_type().getattr("from_toml")?, (slf.get().to_toml(),)))
    }
}

fn stage_or_reference(stage: Option<&Stage>) -> Stage {
    stage.cloned().unwrap_or_else(Stage::reference)
}

/// The native object inside one of the package's wrappers (`_native`), else `obj`.
fn unwrapped<'py>(obj: &Bound<'py, PyAny>) -> Bound<'py, PyAny> {
    obj.getattr("_native").unwrap_or_else(|_| obj.clone())
}

/// The file of an identified object `T` (`of` makes it) or of a path (`load` reads it), and
/// its name; `expected` says what else was expected.
fn file_of<T: pyo3::PyClass, F: Send>(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    expected: &str,
    of: fn(&T) -> (F, String),
    load: fn(&std::path::Path) -> nanoservo::Result<F>,
) -> PyResult<(F, String)> {
    let obj = &unwrapped(obj);
    if let Ok(m) = obj.extract::<PyRef<'_, T>>() {
        return Ok(of(&m));
    }
    let Ok(path) = obj.extract::<PathBuf>() else {
        return Err(PyTypeError::new_err(expected.to_string()));
    };
    let f = detached(py, || load(&path))?;
    Ok((f, path.display().to_string()))
}

/// A model file from an `IdentifiedModel` or a path, and its name.
fn model_file(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<(ModelFile, String)> {
    file_of(
        py,
        obj,
        "design_model: expected a model from nanoservo.identify or a model file's path",
        |m: &IdentifiedModel| (m.model.to_file(&m.origin), m.origin.clone()),
        ModelFile::from_file,
    )
}

/// A hysteresis file from a `HysteresisModel` or a path, and its name.
fn hysteresis_file(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<(HysteresisFile, String)> {
    file_of(
        py,
        obj,
        "hysteresis: expected an element from nanoservo.identify_hysteresis or a file's path",
        |m: &HysteresisModel| (m.model.to_file(&m.origin), m.origin.clone()),
        HysteresisFile::from_file,
    )
}

/// The identified models given and their names.
fn design_source(
    py: Python<'_>,
    design_model: Option<&Bound<'_, PyAny>>,
    hysteresis: Option<&Bound<'_, PyAny>>,
) -> PyResult<(DesignSource, Vec<String>)> {
    let model = design_model.map(|m| model_file(py, m)).transpose()?;
    let element = hysteresis.map(|h| hysteresis_file(py, h)).transpose()?;
    let names = [
        model.as_ref().map(|m| m.1.clone()),
        element.as_ref().map(|h| h.1.clone()),
    ]
    .into_iter()
    .flatten()
    .collect();
    Ok((
        DesignSource {
            model: model.map(|m| m.0),
            hysteresis: element.map(|h| h.0),
        },
        names,
    ))
}

/// What `stage` is designed from: the twin of the identified models in `source` (named
/// `names`), if any, and `params` or the library's default for the design stage; resolved by
/// the library's request layer, as the CLI resolves it.
fn design(
    stage: &Stage,
    source: &DesignSource,
    names: &[String],
    params: Option<&Params>,
) -> nanoservo::Result<Design> {
    DesignRequest {
        source,
        source_names: names,
        params: params.map(|p| (&p.params, "the parameters given")),
        ..DesignRequest::new(&stage.config, &stage.name)
    }
    .resolve()
}

type Series<'py> = Bound<'py, PyArray1<f64>>;

/// `nanoservo track`: the `--json` document and the time series `t, y_ref, y, e, u`.
#[pyfunction]
#[pyo3(signature = (controller, freq_hz, stage = None, params = None, sensing = "measured",
    amplitude_um = None, reference = "triangle", mode1_shift_pct = 0.0, seed = 1,
    design_model = None, hysteresis = None, learn = None, iterations = None, learn_gain = None,
    q_bandwidth_hz = None))]
#[allow(clippy::too_many_arguments)]
#[allow(clippy::type_complexity)]
fn track<'py>(
    py: Python<'py>,
    controller: &str,
    freq_hz: f64,
    stage: Option<PyRef<'py, Stage>>,
    params: Option<PyRef<'py, Params>>,
    sensing: &str,
    amplitude_um: Option<f64>,
    reference: &str,
    mode1_shift_pct: f64,
    seed: u64,
    design_model: Option<&Bound<'py, PyAny>>,
    hysteresis: Option<&Bound<'py, PyAny>>,
    learn: Option<&str>,
    iterations: Option<u32>,
    learn_gain: Option<f64>,
    q_bandwidth_hz: Option<f64>,
) -> PyResult<(String, [Series<'py>; 5])> {
    let learn = match learn {
        Some(name) => {
            let mut s = LearnSpec::new(by_name("learn", name, &LearnKind::ALL, LearnKind::name)?);
            if let Some(n) = iterations {
                s.iterations = n;
            }
            if let Some(g) = learn_gain {
                s.gain = g;
            }
            s.q_bandwidth_hz = q_bandwidth_hz;
            Some(s)
        }
        None if iterations.is_some() || learn_gain.is_some() || q_bandwidth_hz.is_some() => {
            return Err(bad(
                "learn",
                "None",
                "iterations, learn_gain and q_bandwidth_hz need learn=\"ilc\" or \"rc\"",
            ));
        }
        None => None,
    };
    let setup = TrackSetup {
        amplitude_um,
        shape: by_name(
            "reference",
            reference,
            &[Shape::Triangle, Shape::Sine, Shape::Rounded],
            Shape::name,
        )?,
        mode1_shift_pct,
        sensing: by_name("sensing", sensing, &SensingMode::ALL, SensingMode::name)?,
        seed,
        record: true,
        learn,
        ..TrackSetup::new(
            by_name(
                "controller",
                controller,
                &ControllerKind::ALL,
                ControllerKind::name,
            )?,
            freq_hz,
        )
    };
    let stage = stage_or_reference(stage.as_deref());
    let params: Option<Params> = params.as_deref().cloned();
    let (source, files) = design_source(py, design_model, hysteresis)?;
    let (doc, trace) = detached(py, || {
        let d = design(&stage, &source, &files, params.as_ref())?;
        d.check_sensing(setup.sensing)?;
        let t = nanoservo::front::track::run(&setup, &d.params, &stage.config, &d.stage)?;
        let doc = json::track(&t, &stage.name, &d);
        Ok((doc.to_string(), t.outcome.trace))
    })?;
    let tr = trace.ok_or_else(|| PyRuntimeError::new_err("the run kept no time series"))?;
    Ok((
        doc,
        [tr.t, tr.y_ref, tr.y, tr.e, tr.u].map(|v| v.into_pyarray(py)),
    ))
}

/// A linear model identified from a record.
#[pyclass(module = "nanoservo._native", name = "IdentifiedModel", frozen)]
struct IdentifiedModel {
    model: ident::IdentifiedModel,
    origin: String,
}

#[pymethods]
impl IdentifiedModel {
    /// The `identify --json` document.
    fn report_json(&self) -> String {
        // arrays have no file format: `record_format` is null
        json::identify(&self.model, &self.origin, None).to_string()
    }

    /// Zeros (rad/s).
    #[getter]
    fn zeros<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        self.model.zpk.zeros().to_vec().into_pyarray(py)
    }

    /// Poles (rad/s).
    #[getter]
    fn poles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        self.model.zpk.poles().to_vec().into_pyarray(py)
    }

    /// `k` of `G(s) = k prod(s - z) / prod(s - p)`.
    #[getter]
    fn gain(&self) -> f64 {
        self.model.zpk.gain()
    }

    /// Samples from the command column to the DAC.
    #[getter]
    fn delay_samples(&self) -> u32 {
        self.model.delay_samples
    }

    /// The record's sample rate (Hz).
    #[getter]
    fn sample_rate_hz(&self) -> f64 {
        self.model.sample_rate_hz
    }

    /// The response at each of `f_hz`: `G(jω) e^{-jωTd}` (continuous with its delay), or with
    /// `sampled` the exact sampled model `z^-d ZOH{G}` at `z = e^{jωT}`.
    #[pyo3(signature = (f_hz, sampled = false))]
    fn frequency_response<'py>(
        &self,
        py: Python<'py>,
        f_hz: PyReadonlyArray1<'py, f64>,
        sampled: bool,
    ) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        let f = array("f_hz", &f_hz)?;
        if let Some(bad_f) = f.iter().find(|v| !v.is_finite()) {
            return Err(bad("f_hz", bad_f, "frequencies must be finite"));
        }
        let r = detached(py, || {
            if sampled {
                let d = self.model.sampled_model()?;
                f.iter()
                    .map(|&x| {
                        d.freq_response_hz(x).map_err(|source| Error::Lti {
                            context: "sampled model".into(),
                            source,
                        })
                    })
                    .collect()
            } else {
                Ok(f.iter()
                    .map(|&x| self.model.delayed_response_hz(x))
                    .collect::<Vec<_>>())
            }
        })?;
        Ok(r.into_pyarray(py))
    }

    /// The sampled model `z^-d ZOH{G}` as `(A, B, C, D, dt)`.
    #[allow(clippy::type_complexity)]
    fn sampled_state_space<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        f64,
    )> {
        let d = detached(py, || self.model.sampled_model())?;
        let m = |x: &nalgebra::DMatrix<f64>| {
            Array2::from_shape_fn((x.nrows(), x.ncols()), |(i, j)| x[(i, j)]).into_pyarray(py)
        };
        Ok((
            m(&d.ss.a),
            m(&d.ss.b),
            m(&d.ss.c),
            m(&d.ss.d),
            d.sample_period_s,
        ))
    }

    /// The model file (TOML, what `identify --out` writes).
    fn to_toml(&self) -> String {
        self.model.to_file(&self.origin).to_toml()
    }

    /// Write the model file.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        detached(py, || self.model.to_file(&self.origin).write(&path))
    }
}

/// `nanoservo identify` on arrays `t` (s), `u` (V), `y` (V).
#[pyfunction]
#[pyo3(signature = (t, u, y, poles = None, zeros = None, fmin_hz = 10.0, fmax_hz = 1500.0,
    delay_samples = None, estimator = "auto", origin = "arrays".to_string()))]
#[allow(clippy::too_many_arguments)]
fn identify<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    u: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    poles: Option<&Bound<'py, PyAny>>,
    zeros: Option<&Bound<'py, PyAny>>,
    fmin_hz: f64,
    fmax_hz: f64,
    delay_samples: Option<&Bound<'py, PyAny>>,
    estimator: &str,
    origin: String,
) -> PyResult<IdentifiedModel> {
    // the CLI's defaults: orders and delay found from the data
    let delay = match delay_samples {
        None => DelaySpec::Auto { max: 4 },
        Some(d) => match d.extract::<String>() {
            Ok(s) if s == "auto" => DelaySpec::Auto { max: 4 },
            _ => match d.extract::<i64>() {
                Ok(n) if (0..=64).contains(&n) => DelaySpec::Samples(n as u32),
                _ => {
                    return Err(bad(
                        "delay_samples",
                        d.repr()?,
                        "must be an integer in 0..=64 or \"auto\"",
                    ));
                }
            },
        },
    };
    let settings = ident::LinearSettings {
        poles: order("poles", poles)?,
        zeros: order("zeros", zeros)?,
        fmin_hz,
        fmax_hz,
        delay,
        iterations: DEFAULT_ITERATIONS,
        estimator: by_name("estimator", estimator, &Estimator::ALL, Estimator::name)?,
    };
    let (t, u, y) = (array("t", &t)?, array("u", &u)?, array("y", &y)?);
    let model = detached(py, || {
        ident::check_settings(&settings, f64::INFINITY)?;
        let record = Record::from_samples(&t, &u, &y, &origin)?;
        ident::identify(&record, &settings, &origin)
    })?;
    Ok(IdentifiedModel { model, origin })
}

/// A Bouc-Wen element identified from a quasi-static record.
#[pyclass(module = "nanoservo._native", name = "HysteresisModel", frozen)]
struct HysteresisModel {
    model: ident::HysteresisModel,
    origin: String,
}

#[pymethods]
impl HysteresisModel {
    /// The `identify-hysteresis --json` document.
    fn report_json(&self) -> String {
        json::hysteresis(&self.model, &self.origin, None).to_string()
    }

    /// The element's output (sensor V) for the command `u` (V), from its identified state.
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        u: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = array("u", &u)?;
        let y = detached(py, || Ok(self.model.simulate(&u)))?;
        Ok(y.into_pyarray(py))
    }

    /// The element file (TOML, what `identify-hysteresis --out` writes).
    fn to_toml(&self) -> String {
        self.model.to_file(&self.origin).to_toml()
    }

    /// Write the element file.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        detached(py, || self.model.to_file(&self.origin).write(&path))
    }
}

/// `nanoservo identify-hysteresis` on arrays.
#[pyfunction]
#[pyo3(signature = (t, u, y, seed = 1, origin = "arrays".to_string()))]
fn identify_hysteresis<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    u: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    seed: u64,
    origin: String,
) -> PyResult<HysteresisModel> {
    let (t, u, y) = (array("t", &t)?, array("u", &u)?, array("y", &y)?);
    let model = detached(py, || {
        let record = Record::from_samples(&t, &u, &y, &origin)?;
        ident::identify_hysteresis(
            &record,
            HysteresisSettings::with_seed(seed),
            &origin,
            &|_| {},
        )
    })?;
    Ok(HysteresisModel { model, origin })
}

/// `nanoservo experiment chirp|hysteresis` on a stage: the record's `t, u, y`.
#[pyfunction]
#[pyo3(signature = (kind, stage = None, seed = 1, duration_s = None, amplitude_v = None,
    fmin_hz = None, fmax_hz = None, sweep = None))]
#[allow(clippy::too_many_arguments)]
#[allow(clippy::type_complexity)]
fn experiment<'py>(
    py: Python<'py>,
    kind: &str,
    stage: Option<PyRef<'py, Stage>>,
    seed: u64,
    duration_s: Option<f64>,
    amplitude_v: Option<f64>,
    fmin_hz: Option<f64>,
    fmax_hz: Option<f64>,
    sweep: Option<&str>,
) -> PyResult<[Series<'py>; 3]> {
    let stage = stage_or_reference(stage.as_deref());
    let record = match kind {
        "chirp" => {
            let d = Chirp::paper();
            let chirp = Chirp {
                fmin_hz: fmin_hz.unwrap_or(d.fmin_hz),
                fmax_hz: fmax_hz.unwrap_or(d.fmax_hz),
                amplitude_v: amplitude_v.unwrap_or(d.amplitude_v),
                duration_s: duration_s.unwrap_or(d.duration_s),
                sweep: match sweep {
                    Some(s) => by_name("sweep", s, &[Sweep::Linear, Sweep::Log], Sweep::name)?,
                    None => d.sweep,
                },
            };
            detached(py, || ident::run_chirp(&stage.config, seed, &chirp))?.0
        }
        "hysteresis" => {
            if duration_s.is_some() || fmin_hz.is_some() || fmax_hz.is_some() || sweep.is_some() {
                return Err(bad(
                    "kind",
                    "\"hysteresis\"",
                    "takes amplitude_v only (duration_s, fmin_hz, fmax_hz, sweep are a chirp's)",
                ));
            }
            let d = HysteresisCycle::for_stage(&stage.config);
            let cycle = HysteresisCycle {
                amplitude_v: amplitude_v.unwrap_or(d.amplitude_v),
                ..d
            };
            detached(py, || ident::run_hysteresis(&stage.config, seed, &cycle))?.0
        }
        other => {
            return Err(bad(
                "kind",
                format!("`{other}`"),
                "expected one of chirp, hysteresis",
            ));
        }
    };
    let fs = record.sample_rate_hz();
    let t: Vec<f64> = (0..record.len())
        .map(|k| record.t0_s + k as f64 / fs)
        .collect();
    Ok([t, record.u, record.y].map(|v| v.into_pyarray(py)))
}

/// `nanoservo table1 --json`.
#[pyfunction]
#[pyo3(signature = (sensing = "measured", stage = None, params = None, seed = 1,
    design_model = None, hysteresis = None))]
fn table1<'py>(
    py: Python<'py>,
    sensing: &str,
    stage: Option<PyRef<'py, Stage>>,
    params: Option<PyRef<'py, Params>>,
    seed: u64,
    design_model: Option<&Bound<'py, PyAny>>,
    hysteresis: Option<&Bound<'py, PyAny>>,
) -> PyResult<String> {
    let sensing = by_name("sensing", sensing, &SensingMode::ALL, SensingMode::name)?;
    let stage = stage_or_reference(stage.as_deref());
    let params: Option<Params> = params.as_deref().cloned();
    let (source, files) = design_source(py, design_model, hysteresis)?;
    detached(py, || {
        let d = design(&stage, &source, &files, params.as_ref())?;
        d.check_sensing(sensing)?;
        let setup = Setup {
            plant: &stage.config,
            design: &d.stage,
            source: &NO_SOURCE,
        };
        let cells = nanoservo_paper::table1::run(&d.params, setup, sensing, seed)?;
        Ok(nanoservo_paper::table1::document(&cells, &stage.name, &d).to_string())
    })
}

/// Controllers by name (`None`: all; the request keeps the first of repeated names).
fn controllers(names: Option<Vec<String>>) -> PyResult<Vec<ControllerKind>> {
    names
        .unwrap_or_default()
        .iter()
        .map(|n| by_name("controllers", n, &ControllerKind::ALL, ControllerKind::name))
        .collect()
}

/// An ensemble as the Python API takes it: the library's request, the stage and the design.
struct EnsembleArgs {
    request: EnsembleRequest,
    stage: Stage,
    /// The design stage, parameters and how they were made (`design` as `track` resolves it).
    design: Design,
}

impl EnsembleArgs {
    #[allow(clippy::too_many_arguments)]
    fn new(
        samples: i64,
        spread: f64,
        seed: u64,
        controllers_: Option<Vec<String>>,
        freqs_hz: Option<Vec<f64>>,
        extra_delay_pct: f64,
        stage: Option<&Stage>,
        params: Option<&Params>,
    ) -> PyResult<Self> {
        let mut request = EnsembleRequest::new(count("samples", samples)?, spread, seed);
        request.extra_delay_pct = extra_delay_pct;
        request.controllers = controllers(controllers_)?;
        if let Some(f) = freqs_hz {
            request.freqs_hz = f;
        }
        request.check().map_err(lib_err)?;
        let stage = stage_or_reference(stage);
        let design = design(&stage, &DesignSource::default(), &[], params).map_err(lib_err)?;
        Ok(Self {
            request,
            stage,
            design,
        })
    }

    fn plan(&self) -> nanoservo::Result<Plan> {
        self.request.plan(&self.stage.config, &self.design)
    }

    fn document(&self, e: &nanoservo::analysis::Ensemble) -> String {
        json::ensemble(&self.request, &self.stage.name, &self.design, e).to_string()
    }
}

/// An ensemble split into independent samples (stage `i` drawn from the seed and every
/// controller run on it), for a distributed engine: `run(start, stop)` anywhere, `document`
/// of all the blocks in order gives `ensemble`'s result.
#[pyclass(module = "nanoservo._native", name = "EnsemblePlan", frozen)]
struct EnsemblePlan {
    args: EnsembleArgs,
    plan: Plan,
}

#[pymethods]
impl EnsemblePlan {
    #[new]
    #[pyo3(signature = (samples = 200, spread = 10.0, seed = 1, controllers = None,
        freqs_hz = None, extra_delay_pct = 0.0, stage = None, params = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        samples: i64,
        spread: f64,
        seed: u64,
        controllers: Option<Vec<String>>,
        freqs_hz: Option<Vec<f64>>,
        extra_delay_pct: f64,
        stage: Option<PyRef<'_, Stage>>,
        params: Option<PyRef<'_, Params>>,
    ) -> PyResult<Self> {
        let args = EnsembleArgs::new(
            samples,
            spread,
            seed,
            controllers,
            freqs_hz,
            extra_delay_pct,
            stage.as_deref(),
            params.as_deref(),
        )?;
        let plan = detached(py, || args.plan())?;
        Ok(Self { args, plan })
    }

    /// Stages drawn.
    #[getter]
    fn samples(&self) -> usize {
        self.args.request.samples
    }

    /// The `ensemble --json` document of every sample, in this process (all cores).
    fn run_all(&self, py: Python<'_>) -> PyResult<String> {
        detached(py, || {
            let e = self.plan.run(&|_, _| {})?;
            Ok(self.args.document(&e))
        })
    }

    /// Samples `start..stop`: per stage, every controller and frequency's outcome as
    /// `(stage, max_pct, rms_pct)` (`None`: the loop did not hold). Plain Python numbers, so
    /// that the figures cross processes exactly (pickled floats are).
    fn run(&self, py: Python<'_>, start: i64, stop: i64) -> PyResult<Vec<Vec<Outcome>>> {
        let (start, stop) = (count("start", start)?, count("stop", stop)?);
        detached(py, || {
            (start..stop)
                .map(|i| {
                    self.plan
                        .run_sample(i)
                        .map(|v| v.iter().map(|o| (o.index, o.max_pct, o.rms_pct)).collect())
                })
                .collect()
        })
    }

    /// The `ensemble --json` document of every block of [`EnsemblePlan::run`], in order.
    fn document(&self, py: Python<'_>, blocks: Vec<Vec<Vec<Outcome>>>) -> PyResult<String> {
        let samples: Vec<Vec<SampleOutcome>> = blocks
            .into_iter()
            .flatten()
            .map(|s| {
                s.into_iter()
                    .map(|(index, max_pct, rms_pct)| SampleOutcome {
                        index,
                        max_pct,
                        rms_pct,
                    })
                    .collect()
            })
            .collect();
        detached(py, || {
            let e = self.plan.assemble(&samples)?;
            Ok(self.args.document(&e))
        })
    }
}

/// One run of a drawn stage: its index, MAX and RMS (%), `None` if the loop did not hold.
type Outcome = (usize, Option<f64>, Option<f64>);

/// The controllers of the registry, by name, in its order (`nanoservo controllers`).
#[pyfunction(name = "controllers")]
fn controller_names() -> Vec<&'static str> {
    ControllerKind::ALL.iter().map(|k| k.name()).collect()
}

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("NanoservoError", m.py().get_type::<NanoservoError>())?;
    m.add_class::<Stage>()?;
    m.add_class::<Params>()?;
    m.add_class::<IdentifiedModel>()?;
    m.add_class::<HysteresisModel>()?;
    m.add_class::<EnsemblePlan>()?;
    m.add_function(wrap_pyfunction!(track, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(identify_hysteresis, m)?)?;
    m.add_function(wrap_pyfunction!(experiment, m)?)?;
    m.add_function(wrap_pyfunction!(table1, m)?)?;
    m.add_function(wrap_pyfunction!(controller_names, m)?)?;
    Ok(())
}
