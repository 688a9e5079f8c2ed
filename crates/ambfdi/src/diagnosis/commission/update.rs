//! Model updating on the healthy injected records: rotor and bearing parameters fitted so that the
//! plant rows of the test lines (the rotor's dynamic stiffness reduced to the bearings) hold on the
//! machine's own records; Levenberg-Marquardt on the whitened residuals (Levenberg 1944,
//! Marquardt 1963) with a finite-difference Jacobian, uncertainties from `(J^T J)^-1 s^2`.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::bearing::{AmbAxisParams, Bearing};
use crate::correlation::LineSpectra;
use crate::diagnosis::DiagnosisError;
use crate::diagnosis::active::ActiveDetector;
use crate::residual::active::{AxisSpectra, LineModel, LineNoise, line_noise, plant_residuals};
use crate::rig::Rig;

/// A parameter model updating can fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitParameter {
    /// Young's modulus of every shaft element (Pa).
    YoungsModulus,
    /// The mass of disc k (0-based) (kg).
    DiscMass(usize),
    /// Structural damping `beta` (s).
    StructuralBeta,
    /// The AMB negative stiffness kz of every axis (N/m), with ki kept (air gap and km moved).
    Kz,
}

/// Names `--fit` takes.
pub const FIT_NAMES: &str =
    "youngs_modulus, disc_mass (every disc), disc_mass_K (disc K, 1-based), structural_beta, kz";

impl FitParameter {
    /// Parse a comma-separated list (`youngs_modulus,disc_mass,structural_beta,kz`).
    ///
    /// # Errors
    /// [`DiagnosisError::Settings`] naming an unknown parameter or a disc the rig lacks.
    pub fn parse_list(text: &str, rig: &Rig) -> Result<Vec<FitParameter>, DiagnosisError> {
        let mut v = Vec::new();
        for name in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let mut add = |p: FitParameter| {
                if !v.contains(&p) {
                    v.push(p);
                }
            };
            match name {
                "youngs_modulus" => add(FitParameter::YoungsModulus),
                "structural_beta" => add(FitParameter::StructuralBeta),
                "kz" => add(FitParameter::Kz),
                "disc_mass" => {
                    (0..rig.rotor.discs.len()).for_each(|k| add(FitParameter::DiscMass(k)))
                }
                _ => {
                    let k = name
                        .strip_prefix("disc_mass_")
                        .and_then(|k| k.parse::<usize>().ok())
                        .filter(|k| *k >= 1 && *k <= rig.rotor.discs.len());
                    match k {
                        Some(k) => add(FitParameter::DiscMass(k - 1)),
                        None => {
                            return Err(DiagnosisError::Settings(format!(
                                "--fit: `{name}` is not a parameter model updating fits (it fits {FIT_NAMES}; the rig has {} discs)",
                                rig.rotor.discs.len()
                            )));
                        }
                    }
                }
            }
        }
        Ok(v)
    }

    /// Its name.
    pub fn name(self) -> String {
        match self {
            FitParameter::YoungsModulus => "youngs_modulus".into(),
            FitParameter::DiscMass(k) => format!("disc_mass_{}", k + 1),
            FitParameter::StructuralBeta => "structural_beta".into(),
            FitParameter::Kz => "kz".into(),
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            FitParameter::YoungsModulus => "Pa",
            FitParameter::DiscMass(_) => "kg",
            FitParameter::StructuralBeta => "s",
            FitParameter::Kz => "N/m",
        }
    }

    /// Its value in a rig (kz: of the first AMB axis).
    pub fn value(self, rig: &Rig) -> f64 {
        match self {
            FitParameter::YoungsModulus => rig
                .rotor
                .elements
                .first()
                .map(|e| e.youngs_modulus)
                .unwrap_or(f64::NAN),
            FitParameter::DiscMass(k) => rig.rotor.discs[k].mass,
            FitParameter::StructuralBeta => rig.rotor.structural_beta,
            FitParameter::Kz => rig
                .bearings
                .iter()
                .find_map(|b| match b {
                    Bearing::Magnetic(m) => Some(m.z.kz()),
                    _ => None,
                })
                .unwrap_or(f64::NAN),
        }
    }

    /// Scale the parameter of a rig by `f`.
    fn scale(self, rig: &mut Rig, f: f64) {
        match self {
            FitParameter::YoungsModulus => {
                rig.rotor
                    .elements
                    .iter_mut()
                    .for_each(|e| e.youngs_modulus *= f);
            }
            FitParameter::DiscMass(k) => rig.rotor.discs[k].mass *= f,
            FitParameter::StructuralBeta => rig.rotor.structural_beta *= f,
            FitParameter::Kz => {
                // kz = 4 km ib^2 / g^3 and ki = 4 km ib / g^2: g / f and km / f^2 scale kz by f
                // and keep ki.
                let move_axis = |p: &mut AmbAxisParams| {
                    p.air_gap /= f;
                    p.km /= f * f;
                };
                for b in rig.bearings.iter_mut() {
                    if let Bearing::Magnetic(m) = b {
                        move_axis(&mut m.nominal);
                        move_axis(&mut m.y);
                        move_axis(&mut m.z);
                    }
                }
            }
        }
    }
}

/// One fitted parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedParameter {
    /// Name (`youngs_modulus`, `disc_mass_1`, ...).
    pub name: String,
    /// The model's value.
    pub nominal: f64,
    /// The fitted value.
    pub value: f64,
    /// Its standard deviation.
    pub sd: f64,
    /// Unit.
    pub unit: String,
}

/// The outcome of model updating.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelUpdate {
    /// The fitted parameters.
    pub parameters: Vec<FittedParameter>,
    /// Whitened plant-row chi-square per real residual with the model's parameters.
    pub chi2_before: f64,
    /// The same after the fit (the fit's residual; about 1 when the model explains the lines).
    pub chi2_after: f64,
    /// Real residuals.
    pub residuals: usize,
    /// Levenberg-Marquardt iterations.
    pub iterations: usize,
    /// The updated rig.
    pub rig: Rig,
}

/// The rig with parameters scaled by `exp(theta)`.
fn updated(rig: &Rig, params: &[FitParameter], theta: &DVector<f64>) -> Rig {
    let mut r = rig.clone();
    for (p, t) in params.iter().zip(theta.iter()) {
        p.scale(&mut r, t.exp());
    }
    r
}

/// One record's spectra at its kept lines, with the noise of its own scatter.
struct Prepared {
    spectra: AxisSpectra,
    noise: LineNoise,
    omega: Vec<f64>,
    speed: f64,
}

/// Fit `params` of `rig` to healthy records `(spectra, speed rad/s)` of a detector's test lines.
///
/// # Errors
/// [`DiagnosisError::Data`] for no parameter, too few residuals or a fit that leaves the loop
/// unstable; the errors of the line model.
pub fn update_model(
    ad: &ActiveDetector,
    rig: &Rig,
    records: &[(&LineSpectra, f64)],
    params: &[FitParameter],
) -> Result<ModelUpdate, DiagnosisError> {
    if params.is_empty() {
        return Err(DiagnosisError::Data("--fit names no parameter".into()));
    }
    let h = 1.0 / ad.design.rate_hz;
    let mut prepared = Vec::new();
    for (spec, speed) in records {
        let lines = ad.kept_lines(*speed);
        let adk = ad.restricted(rig, *speed, &lines)?;
        let s = AxisSpectra::new(&spec.select(&lines), &adk.model)?;
        let noise = line_noise(&adk.model, &s, s.periods());
        prepared.push(Prepared {
            spectra: s,
            noise,
            omega: adk.model.omega.clone(),
            speed: *speed,
        });
    }
    let residuals = |theta: &DVector<f64>| -> Result<Vec<f64>, DiagnosisError> {
        let r = updated(rig, params, theta);
        let mut v = Vec::new();
        for p in &prepared {
            let cl = r.closed_loop_at(p.speed)?;
            let model = LineModel::new(&cl, &p.omega, h)?;
            v.extend(plant_residuals(&model, &p.spectra, &p.noise));
        }
        Ok(v)
    };
    let cost = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
    let np = params.len();
    let mut theta = DVector::zeros(np);
    let mut r = residuals(&theta)?;
    let n = r.len();
    if n <= np {
        return Err(DiagnosisError::Data(format!(
            "{n} residuals cannot fit {np} parameters"
        )));
    }
    let before = cost(&r);
    let mut c = before;
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let mut jac = DMatrix::zeros(n, np);
    for it in 0..40 {
        iterations = it + 1;
        let step = 1e-5;
        for j in 0..np {
            let mut t = theta.clone();
            t[j] += step;
            let rj = residuals(&t)?;
            for i in 0..n {
                jac[(i, j)] = (rj[i] - r[i]) / step;
            }
        }
        let jtj = jac.transpose() * &jac;
        let g = jac.transpose() * DVector::from_column_slice(&r);
        let mut improved = false;
        for _ in 0..12 {
            let mut a = jtj.clone();
            for k in 0..np {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(delta) = a.lu().solve(&(-&g)) else {
                lambda *= 10.0;
                continue;
            };
            let t = &theta + &delta;
            match residuals(&t) {
                Ok(rt) if cost(&rt) < c => {
                    let gain = (c - cost(&rt)) / c;
                    theta = t;
                    r = rt;
                    c = cost(&r);
                    lambda = (lambda / 3.0).max(1e-9);
                    improved = gain > 1e-10;
                    break;
                }
                _ => lambda *= 4.0,
            }
        }
        if !improved {
            break;
        }
    }
    let s2 = c / (n - np) as f64;
    let cov = (jac.transpose() * &jac)
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(np, np, f64::NAN));
    let rig_out = updated(rig, params, &theta);
    rig_out.closed_loop()?.require_stable()?;
    let parameters = params
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let value = p.value(&rig_out);
            FittedParameter {
                name: p.name(),
                nominal: p.value(rig),
                value,
                sd: value.abs() * (cov[(k, k)] * s2.max(1.0)).max(0.0).sqrt(),
                unit: p.unit().into(),
            }
        })
        .collect();
    Ok(ModelUpdate {
        parameters,
        chi2_before: before / n as f64,
        chi2_after: c / n as f64,
        residuals: n,
        iterations,
        rig: rig_out,
    })
}
