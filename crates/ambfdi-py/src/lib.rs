//! Python bindings of ambfdi: `import ambfdi`. Thin conversions only (numpy arrays, dicts,
//! exceptions); everything else is the library's entry points. The package `ambfdi`
//! (`python/ambfdi/__init__.py`, stubs in `__init__.pyi`) re-exports this module.

use std::path::{Path, PathBuf};

use numpy::ndarray::{Array2, ShapeBuilder};
use numpy::{Complex64, IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use ambfdi::analysis::{self, ModalResult, ModalSettings, Mode};
use ambfdi::config::{self, RigConfig};
use ambfdi::diagnosis::{self, Detector as LibDetector};
use ambfdi::record::{ChannelMap, ColumnBuffer, MemorySource, ReadOptions, Record};
use ambfdi::rig::rpm_to_rad_s;
use ambfdi::simulation::{self, ChannelKind, RunOptions, SimulationPlan, View};

pyo3::create_exception!(
    _ambfdi,
    AmbfdiError,
    PyException,
    "An error of the ambfdi library (a bad rig file, record or argument); the message is the library's."
);

/// The library's error as a Python exception, with its chain of causes.
fn err(e: impl std::error::Error) -> PyErr {
    let mut msg = e.to_string();
    let mut src = e.source();
    while let Some(s) = src {
        let m = s.to_string();
        if !msg.contains(&m) {
            msg.push_str(": ");
            msg.push_str(&m);
        }
        src = s.source();
    }
    AmbfdiError::new_err(msg)
}

fn bad(msg: String) -> PyErr {
    AmbfdiError::new_err(msg)
}

/// What `Rig.simulate` returns: labels, times and samples.
type Simulated<'py> = (
    Vec<String>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
);

/// A test rig: the rotor, its bearings and controllers, excitation and detector settings, from a
/// rig file (TOML).
#[pyclass(module = "ambfdi", frozen)]
pub struct Rig {
    cfg: RigConfig,
}

fn view_of(s: &str) -> PyResult<View> {
    View::parse(s).ok_or_else(|| bad(format!("view `{s}`: expected `true` or `sensor`")))
}

fn modes_dict<'py>(py: Python<'py>, modes: &[Mode]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let col = |f: fn(&Mode) -> f64| modes.iter().map(f).collect::<Vec<f64>>().into_pyarray(py);
    d.set_item("natural_frequency_hz", col(|m| m.natural_frequency_hz))?;
    d.set_item("damped_frequency_hz", col(|m| m.damped_frequency_hz))?;
    d.set_item("damping_ratio", col(|m| m.damping_ratio))?;
    d.set_item("mechanical_fraction", col(|m| m.mechanical_fraction))?;
    let whirl: Vec<String> = modes
        .iter()
        .map(|m| {
            serde_json::to_value(m.whirl)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default()
        })
        .collect();
    d.set_item("whirl", whirl)?;
    let ev: Vec<Complex64> = modes
        .iter()
        .map(|m| Complex64::new(m.eigenvalue[0], m.eigenvalue[1]))
        .collect();
    d.set_item("eigenvalue", ev.into_pyarray(py))?;
    Ok(d)
}

fn model_dict<'py>(py: Python<'py>, m: &ModalResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("speed_rpm", m.speed_rpm)?;
    d.set_item("n_dof", m.n_dof)?;
    d.set_item("n_states", m.n_states)?;
    d.set_item("stable", m.stable)?;
    d.set_item("max_real_part", m.max_real_part)?;
    let ev: Vec<Complex64> = m
        .eigenvalues
        .iter()
        .map(|e| Complex64::new(e[0], e[1]))
        .collect();
    d.set_item("eigenvalues", ev.into_pyarray(py))?;
    d.set_item("modes", modes_dict(py, &m.modes)?)?;
    Ok(d)
}

/// A column-major matrix (`rows x cols`, data column by column) as a numpy array without a copy.
fn matrix<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    data: Vec<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = Array2::from_shape_vec((rows, cols).f(), data)
        .map_err(|e| bad(format!("internal shape error: {e}")))?;
    Ok(a.into_pyarray(py))
}

#[pymethods]
impl Rig {
    /// The embedded reference rig (Silva & Pederiva, paper Table 2).
    #[staticmethod]
    fn default() -> PyResult<Rig> {
        Ok(Rig {
            cfg: config::load(None).map_err(err)?,
        })
    }

    /// A rig from a rig file: a path, or the TOML text itself.
    #[staticmethod]
    #[pyo3(signature = (path_or_text))]
    fn from_toml(path_or_text: &Bound<'_, PyAny>) -> PyResult<Rig> {
        let s: String = match path_or_text.extract::<PathBuf>() {
            Ok(p) if !path_or_text.is_instance_of::<PyString>() => {
                return Ok(Rig {
                    cfg: config::load(Some(&p)).map_err(err)?,
                });
            }
            _ => path_or_text.extract()?,
        };
        let cfg = if s.contains('\n') || s.contains('=') {
            config::parse(&s, "<text>")
        } else {
            config::load(Some(Path::new(&s)))
        };
        Ok(Rig {
            cfg: cfg.map_err(err)?,
        })
    }

    /// The rig file's TOML text.
    fn to_toml(&self) -> String {
        self.cfg.text.clone()
    }

    /// The rig's name.
    #[getter]
    fn name(&self) -> String {
        self.cfg.rig.name.clone()
    }

    /// The operating speed (rpm).
    #[getter]
    fn speed_rpm(&self) -> f64 {
        self.cfg.rig.speed_rpm()
    }

    /// The AMB axes (`y1`, `z1`, ...).
    #[getter]
    fn amb_axes(&self) -> Vec<String> {
        self.cfg.rig.amb_axes().iter().map(|a| a.label()).collect()
    }

    /// The rig's fingerprint (what a detector is trained for).
    #[getter]
    fn hash(&self) -> String {
        self.cfg.rig.hash()
    }

    /// Modes of the closed loop at `speed_rpm` (the operating speed when None): a dict with
    /// `eigenvalues` (complex array, every eigenvalue), `stable`, `max_real_part` and `modes`
    /// (arrays `natural_frequency_hz`, `damped_frequency_hz`, `damping_ratio`,
    /// `mechanical_fraction`, `eigenvalue`, and the list `whirl`), as `ambfdi model --json`.
    #[pyo3(signature = (speed_rpm=None))]
    fn model<'py>(&self, py: Python<'py>, speed_rpm: Option<f64>) -> PyResult<Bound<'py, PyDict>> {
        let speed = speed_rpm.map_or(self.cfg.rig.speed, rpm_to_rad_s);
        let m = py
            .detach(|| {
                let cl = self
                    .cfg
                    .rig
                    .closed_loop_at(speed)
                    .map_err(|e| e.to_string())?;
                analysis::modal_analysis(&cl, &ModalSettings::default()).map_err(|e| e.to_string())
            })
            .map_err(bad)?;
        model_dict(py, &m)
    }

    /// Modes at each speed of `speeds` (rpm): a list of dicts (`speed_rpm`, `stable`,
    /// `max_real_part`, `modes` as in `model`).
    fn campbell<'py>(&self, py: Python<'py>, speeds: Vec<f64>) -> PyResult<Bound<'py, PyList>> {
        let c = py
            .detach(|| analysis::campbell(&self.cfg.rig, &speeds, false))
            .map_err(err)?;
        let out = PyList::empty(py);
        for p in &c.points {
            let d = PyDict::new(py);
            d.set_item("speed_rpm", p.speed_rpm)?;
            d.set_item("stable", p.stable)?;
            d.set_item("max_real_part", p.max_real_part)?;
            d.set_item("modes", modes_dict(py, &p.modes)?)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// Stationary correlations of the states (Lyapunov + harmonic) at `noise_percent` (the rig
    /// file's level when None) and `speed_rpm`: `(labels, P)`, `P[i, j] = E[x_i x_j]`, as
    /// `ambfdi covariance --json`.
    #[pyo3(signature = (noise_percent=None, speed_rpm=None))]
    fn covariance<'py>(
        &self,
        py: Python<'py>,
        noise_percent: Option<f64>,
        speed_rpm: Option<f64>,
    ) -> PyResult<(Vec<String>, Bound<'py, PyArray2<f64>>)> {
        let rig = self.rig_at(speed_rpm, noise_percent)?;
        let c = py
            .detach(|| {
                let cl = rig.closed_loop().map_err(|e| e.to_string())?;
                analysis::covariance(&cl, &rig.excitation).map_err(|e| e.to_string())
            })
            .map_err(bad)?;
        let n = c.p.nrows();
        let p = matrix(py, n, n, c.p.as_slice().to_vec())?;
        Ok((c.state_labels, p))
    }

    /// Simulate the rig (with `faults`, e.g. `["sensor-gain:z4=16000"]`, and test signals
    /// injected into the AMB axes `inject`) for `duration` s at `rate` Hz: `(labels, t, X)`,
    /// `X[k, c]` the value of channel `labels[c]` at `t[k]`, as `ambfdi simulate`.
    #[pyo3(signature = (duration=4.0, rate=10000.0, noise_percent=None, seed=1, faults=Vec::new(), inject=Vec::new(), channels=None, view="true", speed_rpm=None, inject_level=None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        duration: f64,
        rate: f64,
        noise_percent: Option<f64>,
        seed: u64,
        faults: Vec<String>,
        inject: Vec<String>,
        channels: Option<Vec<String>>,
        view: &str,
        speed_rpm: Option<f64>,
        inject_level: Option<f64>,
    ) -> PyResult<Simulated<'py>> {
        if !(rate.is_finite() && rate > 0.0 && duration.is_finite() && duration > 0.0) {
            return Err(bad(format!(
                "duration {duration} s at rate {rate} Hz: both must be finite and positive"
            )));
        }
        let n = (duration * rate).round() as u64;
        if n < 2 {
            return Err(bad(format!(
                "{duration} s at {rate} Hz is fewer than 2 samples"
            )));
        }
        let view = view_of(view)?;
        let base = self.rig_at(speed_rpm, noise_percent)?;
        let mut all = config::faults(&self.cfg).map_err(err)?;
        for f in &faults {
            all.extend(ambfdi::fault::parse_fault(f).map_err(err)?);
        }
        let rig = ambfdi::fault::apply(&base, &all).map_err(err)?;
        let injection =
            config::injection_settings(&self.cfg, &inject, inject_level).map_err(err)?;
        let buffer = py
            .detach(|| -> Result<ColumnBuffer, String> {
                let s = |e: &dyn std::fmt::Display| e.to_string();
                let cl = rig.closed_loop().map_err(|e| s(&e))?;
                let design = match &injection {
                    Some(i) => Some(
                        analysis::design_injection(
                            &base.closed_loop().map_err(|e| s(&e))?,
                            &base.excitation,
                            i,
                            rate,
                        )
                        .map_err(|e| s(&e))?,
                    ),
                    None => None,
                };
                let mut labels =
                    channels.unwrap_or_else(|| simulation::default_channel_labels(&cl));
                let signals = design
                    .as_ref()
                    .map(|d| d.signals.clone())
                    .unwrap_or_default();
                for ax in cl.axes().iter().filter(|_| !signals.is_empty()) {
                    labels.push(ChannelKind::Command.label(ax.id));
                    labels.push(ChannelKind::CoilCurrent.label(ax.id));
                }
                for sig in &signals {
                    labels.push(ChannelKind::TestSignal.label(sig.axis));
                }
                let plan = SimulationPlan::with_injection(
                    &cl,
                    &rig.excitation,
                    &labels,
                    view,
                    rate,
                    &signals,
                )
                .map_err(|e| s(&e))?;
                let mut buf = ColumnBuffer::new(&labels);
                let opts = RunOptions {
                    seed,
                    n_samples: n,
                    stationary_start: true,
                };
                simulation::run(&plan, opts, &mut buf, &mut |_| {}).map_err(|e| s(&e))?;
                Ok(buf)
            })
            .map_err(bad)?;
        let rows = buffer.t.len();
        let cols = buffer.labels.len();
        let mut flat = Vec::with_capacity(rows * cols);
        for c in buffer.columns {
            flat.extend(c);
        }
        let x = matrix(py, rows, cols, flat)?;
        Ok((buffer.labels, buffer.t.into_pyarray(py), x))
    }

    fn __repr__(&self) -> String {
        format!(
            "Rig({:?}, {} rpm, AMB axes {})",
            self.cfg.rig.name,
            self.cfg.rig.speed_rpm(),
            self.amb_axes().join(",")
        )
    }
}

impl Rig {
    fn rig_at(
        &self,
        speed_rpm: Option<f64>,
        noise_percent: Option<f64>,
    ) -> PyResult<ambfdi::rig::Rig> {
        let speed = match speed_rpm {
            None => self.cfg.rig.speed,
            Some(r) if r.is_finite() && r >= 0.0 => rpm_to_rad_s(r),
            Some(r) => return Err(bad(format!("speed {r} rpm: must be finite and >= 0"))),
        };
        let mut rig = self.cfg.rig.with_speed(speed);
        if let Some(p) = noise_percent {
            if !(p.is_finite() && p >= 0.0) {
                return Err(bad(format!(
                    "noise {p} %: must be a finite percentage >= 0"
                )));
            }
            rig.excitation.noise = rig.excitation.noise.at_level(p);
        }
        Ok(rig)
    }
}

/// A trained detector: networks, thresholds and fault signatures for one rig.
#[pyclass(module = "ambfdi", frozen)]
pub struct Detector {
    d: LibDetector,
}

/// Python's `json.loads` of a JSON value.
fn to_python<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| bad(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The columns of a dict of arrays or a data frame, `t` first.
fn columns_of(data: &Bound<'_, PyAny>) -> PyResult<Vec<(String, Vec<f64>)>> {
    let py = data.py();
    let np = py.import("numpy")?;
    let names: Vec<Bound<'_, PyAny>> = if data.hasattr("columns")? && data.hasattr("to_numpy")? {
        data.getattr("columns")?
            .try_iter()?
            .collect::<PyResult<_>>()?
    } else {
        data.call_method0("keys")?
            .try_iter()?
            .collect::<PyResult<_>>()?
    };
    let mut out = Vec::with_capacity(names.len());
    for key in names {
        let name: String = key.str()?.extract()?;
        let value = data.get_item(&key)?;
        let arr = np.call_method1("ascontiguousarray", (value, "float64"))?;
        let arr: PyReadonlyArray1<'_, f64> = arr.extract().map_err(|_| {
            bad(format!(
                "column `{name}`: expected a one-dimensional array of numbers"
            ))
        })?;
        out.push((name, arr.as_slice()?.to_vec()));
    }
    if let Some(i) = out.iter().position(|(n, _)| n == "t") {
        let t = out.remove(i);
        out.insert(0, t);
    }
    Ok(out)
}

#[pymethods]
impl Detector {
    /// Train a detector on the healthy model of `rig` (`ambfdi train`): `seed` of the training
    /// set, restarts and calibration; `inject` AMB axes for active diagnosis (e.g.
    /// `["z1", "z4"]`); `samples` training samples (the rig file's, 400 by default).
    #[staticmethod]
    #[pyo3(signature = (rig, seed=1, inject=None, samples=None, inject_level=None))]
    fn train(
        py: Python<'_>,
        rig: &Rig,
        seed: u64,
        inject: Option<Vec<String>>,
        samples: Option<usize>,
        inject_level: Option<f64>,
    ) -> PyResult<Detector> {
        let mut s = config::detector_settings(&rig.cfg).map_err(err)?;
        s.training.seed = seed;
        s.training.network.lm.seed = seed;
        s.calibration.seed = seed;
        if let Some(n) = samples {
            if n < 10 {
                return Err(bad(format!("samples {n}: at least 10 are needed")));
            }
            s.training.samples = n;
        }
        let axes = inject.unwrap_or_default();
        if !axes.is_empty() || inject_level.is_some() {
            s.injection = config::injection_settings(&rig.cfg, &axes, inject_level).map_err(err)?;
        }
        let d = py
            .detach(|| diagnosis::train_detector(&rig.cfg.rig, &s, &|_| {}))
            .map_err(err)?;
        Ok(Detector { d })
    }

    /// Load a detector written by `ambfdi train` or `Detector.save`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Detector> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", path.display()))
        })?;
        let d =
            LibDetector::from_json(&text).map_err(|e| bad(format!("{}: {e}", path.display())))?;
        Ok(Detector { d })
    }

    /// Write the detector as JSON (whole or not at all).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        ambfdi::record::write_atomic(&path, self.d.to_json().as_bytes()).map_err(err)
    }

    /// The channels the detector reads.
    #[getter]
    fn channels(&self) -> Vec<String> {
        self.d.channels()
    }

    /// The rig it was trained for.
    #[getter]
    fn rig_name(&self) -> String {
        self.d.rig_name.clone()
    }

    /// Its sample rate (Hz): records must have it.
    #[getter]
    fn rate_hz(&self) -> f64 {
        self.d.calibration.rate_hz
    }

    /// Diagnose a record: `data` is a path (.csv, .mat, .h5, .parquet) or a dict of 1-D arrays
    /// (a pandas DataFrame works) with a time column `t` and the channels by label. Returns the
    /// document of `ambfdi detect --json` as dicts and lists. `map` is a channel map (the path of
    /// its TOML file), for data with a logger's columns and units (`ambfdi detect --map`).
    #[pyo3(signature = (data, map=None, view=None, window=None, speed_rpm=None))]
    fn detect<'py>(
        &self,
        py: Python<'py>,
        data: &Bound<'py, PyAny>,
        map: Option<&Bound<'py, PyAny>>,
        view: Option<&str>,
        window: Option<f64>,
        speed_rpm: Option<f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let map = match map {
            None => None,
            // A string with a line break is the map's text; anything else names its file.
            Some(m) => Some(match m.extract::<String>() {
                Ok(text) if text.contains('\n') => {
                    ChannelMap::parse(&text, "<map>").map_err(err)?
                }
                _ => {
                    let p: PathBuf = m.extract().map_err(|_| {
                        bad("map= takes the path of a channel map (TOML) or its text".into())
                    })?;
                    ChannelMap::load(&p).map_err(err)?
                }
            }),
        };
        let options = ReadOptions {
            view: view.map(view_of).transpose()?,
            window_s: window,
            speed_rpm,
            map,
        };
        let record = if let Ok(p) = data.extract::<PathBuf>() {
            py.detach(|| Record::read(&p, &self.d, &options))
                .map_err(err)?
        } else {
            let cols = columns_of(data)?;
            let mut src = MemorySource::new("<data>", cols).map_err(err)?;
            py.detach(|| Record::from_source(&mut src, None, &self.d, &options))
                .map_err(err)?
        };
        let diagnosis = py
            .detach(|| diagnosis::diagnose(&self.d, &record))
            .map_err(err)?;
        let mut v = serde_json::to_value(&diagnosis).map_err(|e| bad(e.to_string()))?;
        if let Some(o) = v.as_object_mut() {
            o.insert(
                "text".into(),
                serde_json::Value::String(diagnosis.to_string()),
            );
        }
        to_python(py, &v)
    }

    fn __repr__(&self) -> String {
        format!(
            "Detector(rig {:?}, {} networks, {} Hz)",
            self.d.rig_name,
            self.d.networks.len(),
            self.d.calibration.rate_hz
        )
    }
}

/// The ambfdi library from Python: rigs, modes, covariances, simulations, detectors, diagnoses.
#[pymodule]
fn _ambfdi(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Rig>()?;
    m.add_class::<Detector>()?;
    m.add("AmbfdiError", m.py().get_type::<AmbfdiError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
