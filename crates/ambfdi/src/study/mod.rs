//! The paper's study, end to end (`ambfdi reproduce`): train a detector on the embedded rig, then
//! Table 3 (healthy at 10/20/30 % noise), Table 4 (sensor gain) and Table 5 (bias current), each
//! case a seeded simulation of 8 windows of 4 s, with the published values beside ours and an
//! account of what reproduces, computed from the results.

mod account;
pub mod paper;

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::diagnosis::{
    Detector, DetectorSettings, Diagnosis, DiagnosisError, RecordSettings, Stage, diagnose,
    simulate_evidence, train_detector,
};
use crate::fault::{Fault, apply, format_faults, parse_fault};
use crate::rig::Rig;
use crate::simulation::View;

/// The most windows per case: 21 cases of `windows` simulated windows of 4 s each (200 windows
/// are about 5 hours of simulated signal).
pub const MAX_WINDOWS: usize = 200;

/// Settings of the study.
///
/// | name | default | unit | range |
/// |---|---|---|---|
/// | `seed` | 1 | - | any |
/// | `windows` | 8 | - | 2..=[`MAX_WINDOWS`] |
/// | `window_s` | 4 | s | > 0 |
/// | `noise_percent` | 30 | % | >= 0 (Tables 4-5) |
/// | `view` | true | - | the paper's |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudySettings {
    /// Master seed (training, calibration and every case derive from it).
    pub seed: u64,
    /// Windows per case.
    pub windows: usize,
    /// Window (s).
    pub window_s: f64,
    /// Noise of Tables 4 and 5 (%).
    pub noise_percent: f64,
    /// Measurement view.
    pub view: View,
    /// Also diagnose the fault cases with test signals (beyond the paper).
    pub active: bool,
}

impl Default for StudySettings {
    fn default() -> Self {
        StudySettings {
            seed: 1,
            windows: 8,
            window_s: 4.0,
            noise_percent: 30.0,
            view: View::True,
            active: true,
        }
    }
}

/// One row of a table.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CaseResult {
    /// `table3`, `table4` or `table5`.
    pub table: String,
    /// The case in the fault grammar (`healthy` for Table 3).
    pub case: String,
    /// Noise level (%).
    pub noise_percent: f64,
    /// Seed of the case's simulation.
    pub seed: u64,
    /// MSD (%) of the paper's four networks.
    pub msd: BTreeMap<String, f64>,
    /// MSD (%) of every network (y twins included).
    pub msd_all: BTreeMap<String, f64>,
    /// The level variant (%) of the paper's four networks.
    pub level: BTreeMap<String, f64>,
    /// The paper's published values.
    pub paper: BTreeMap<String, f64>,
    /// The diagnosis.
    pub diagnosis: Diagnosis,
}

/// The whole study.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyResult {
    /// Settings.
    pub settings: StudySettings,
    /// ambfdi version.
    pub version: String,
    /// The trained detector (networks, thresholds, signatures).
    pub detector: Detector,
    /// Table 3 rows.
    pub table3: Vec<CaseResult>,
    /// Table 4 rows.
    pub table4: Vec<CaseResult>,
    /// Table 5 rows.
    pub table5: Vec<CaseResult>,
    /// What reproduces and what does not, and why (computed from the rows).
    pub account: Vec<String>,
    /// The cases of Tables 4 and 5 under active diagnosis (test signals on the z axes; beyond the
    /// paper), beside the passive result.
    #[serde(default)]
    pub active: Option<ActiveStudy>,
}

/// Active diagnosis of the study's fault cases.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ActiveStudy {
    /// The test signals and what they add.
    pub design: crate::analysis::InjectionDesign,
    /// One row per case of Tables 4 and 5.
    pub rows: Vec<ActiveCase>,
    /// Model-computed indistinguishable pairs per view.
    pub signatures: Vec<crate::diagnosis::active::ActiveSignatureTable>,
}

/// One case under active diagnosis.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ActiveCase {
    /// `table4` or `table5`.
    pub table: String,
    /// The case in the fault grammar.
    pub case: String,
    /// Seed of the record.
    pub seed: u64,
    /// The diagnosis with the test-signal rows alone.
    pub diagnosis: Diagnosis,
    /// Status of the passive (paper) diagnosis of the same case, from its table.
    pub passive_status: crate::diagnosis::Status,
    /// Largest relative error (%) of the estimates at the faulty axes against the injected truth.
    pub estimate_error_percent: Option<f64>,
}

impl StudyResult {
    /// Every row of the three tables.
    pub fn rows(&self) -> impl Iterator<Item = &CaseResult> {
        self.table3
            .iter()
            .chain(self.table4.iter())
            .chain(self.table5.iter())
    }
}

fn case_seed(seed: u64, index: usize) -> u64 {
    seed.wrapping_mul(0xD134_2543_DE82_EF95)
        .wrapping_add(0x5EED_0000 + index as u64)
}

/// Run the study on a rig (the embedded reference rig for the paper's tables).
///
/// # Errors
/// A failure of training or of any case's simulation.
pub fn run_study(
    rig: &Rig,
    detector_settings: &DetectorSettings,
    settings: &StudySettings,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<StudyResult, DiagnosisError> {
    if !(2..=MAX_WINDOWS).contains(&settings.windows) {
        return Err(DiagnosisError::Settings(format!(
            "windows = {}: the study takes 2 to {MAX_WINDOWS} windows per case",
            settings.windows
        )));
    }
    let mut ds = detector_settings.clone();
    ds.training.seed = settings.seed;
    ds.training.network.lm.seed = settings.seed;
    ds.calibration.seed = settings.seed;
    ds.calibration.window_s = settings.window_s;
    ds.calibration.windows = settings.windows;
    let detector = train_detector(rig, &ds, &|s| {
        if s != Stage::Samples {
            progress("training");
        }
    })?;
    progress("trained");
    type Job = (String, String, f64, Vec<Fault>, [f64; 4]);
    let mut jobs: Vec<Job> = Vec::new();
    for (noise, vals) in paper::TABLE3 {
        jobs.push(("table3".into(), "healthy".into(), noise, vec![], vals));
    }
    for (case, vals) in paper::TABLE4.iter().chain(paper::TABLE5.iter()) {
        let faults = parse_fault(case).map_err(|e| DiagnosisError::Settings(e.to_string()))?;
        let table = if case.starts_with("sensor") {
            "table4"
        } else {
            "table5"
        };
        jobs.push((
            table.into(),
            format_faults(&faults),
            settings.noise_percent,
            faults,
            *vals,
        ));
    }
    let rows: Result<Vec<CaseResult>, DiagnosisError> = jobs
        .par_iter()
        .enumerate()
        .map(|(i, (table, case, noise, faults, vals))| {
            let mut r = apply(rig, faults)?;
            r.excitation.noise = r.excitation.noise.at_level(*noise);
            let seed = case_seed(settings.seed, i);
            let evidence = simulate_evidence(
                &detector,
                &r,
                &RecordSettings {
                    rate_hz: detector.calibration.rate_hz,
                    window_s: settings.window_s,
                    windows: settings.windows,
                    seed,
                    view: settings.view,
                },
            )?;
            let diagnosis = diagnose(&detector, &evidence)?;
            let det = diagnosis.passive.clone().ok_or_else(|| {
                DiagnosisError::Data("the study's detector has no networks".into())
            })?;
            let pick = |m: &BTreeMap<String, f64>| -> BTreeMap<String, f64> {
                paper::NETWORKS
                    .iter()
                    .filter_map(|n| m.get(*n).map(|v| (n.to_string(), *v)))
                    .collect()
            };
            progress(case);
            Ok(CaseResult {
                table: table.clone(),
                case: case.clone(),
                noise_percent: *noise,
                seed,
                msd: pick(&det.msd),
                msd_all: det.msd.clone(),
                level: pick(&det.level),
                paper: paper::NETWORKS
                    .iter()
                    .zip(vals.iter())
                    .map(|(n, v)| (n.to_string(), *v))
                    .collect(),
                diagnosis,
            })
        })
        .collect();
    let rows = rows?;
    let of = |t: &str| {
        rows.iter()
            .filter(|r| r.table == t)
            .cloned()
            .collect::<Vec<_>>()
    };
    let (table3, table4, table5) = (of("table3"), of("table4"), of("table5"));
    let active = if settings.active {
        progress("active");
        Some(active_study(rig, settings, &table4, &table5)?)
    } else {
        None
    };
    let mut account = account::account(&detector, &table3, &table4, &table5, settings.view);
    if let Some(a) = &active {
        account.push(account::active_account(a, settings.view));
    }
    Ok(StudyResult {
        settings: settings.clone(),
        version: env!("CARGO_PKG_VERSION").into(),
        detector,
        table3,
        table4,
        table5,
        account,
        active,
    })
}

/// Simulate every fault case of Tables 4 and 5 with test signals on the rig's z axes and
/// diagnose it actively.
fn active_study(
    rig: &Rig,
    settings: &StudySettings,
    table4: &[CaseResult],
    table5: &[CaseResult],
) -> Result<ActiveStudy, DiagnosisError> {
    let axes: Vec<crate::bearing::AxisId> = rig
        .amb_axes()
        .into_iter()
        .filter(|a| a.direction == crate::rotor::Direction::Z)
        .collect();
    let inj = crate::excitation::InjectionSettings::multisine(axes);
    let ad =
        crate::diagnosis::active::build_active(rig, &inj, 1e4, settings.window_s, settings.seed)?;
    let detector = Detector::active_only(rig, ad.clone());
    let rows: Result<Vec<ActiveCase>, DiagnosisError> = table4
        .iter()
        .chain(table5.iter())
        .enumerate()
        .collect::<Vec<_>>()
        .par_iter()
        .map(|(i, r)| {
            let faults =
                parse_fault(&r.case).map_err(|e| DiagnosisError::Settings(e.to_string()))?;
            let mut fr = apply(rig, &faults)?;
            fr.excitation.noise = fr.excitation.noise.at_level(settings.noise_percent);
            let seed = case_seed(settings.seed, 1000 + i);
            let evidence = simulate_evidence(
                &detector,
                &fr,
                &RecordSettings {
                    rate_hz: ad.design.rate_hz,
                    window_s: settings.window_s,
                    windows: settings.windows,
                    seed,
                    view: settings.view,
                },
            )?;
            let d = diagnose(&detector, &evidence)?;
            let err = faults
                .iter()
                .filter_map(|f| {
                    let e = d
                        .candidates()
                        .into_iter()
                        .find(|x| x.kind == f.kind && x.location == f.location)?
                        .estimate?;
                    Some(100.0 * ((e.value - f.value) / f.value).abs())
                })
                .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
            Ok(ActiveCase {
                table: r.table.clone(),
                case: r.case.clone(),
                seed,
                diagnosis: d,
                passive_status: r.diagnosis.status,
                estimate_error_percent: err,
            })
        })
        .collect();
    Ok(ActiveStudy {
        design: ad.design.clone(),
        rows: rows?,
        signatures: ad.signatures.clone(),
    })
}
