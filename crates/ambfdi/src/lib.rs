//! # ambfdi
//!
//! Model-based fault detection and isolation for flexible rotors on active magnetic bearings
//! (AMB), after Silva & Pederiva, *Electrical Fault Detection in a Rotor Supported by Active
//! Magnetic Bearing*; every convention the paper leaves open is fixed in `docs/method.md`.
//!
//! The modules follow the pipeline, arrows one way (a test reads the source and checks it):
//!
//! ```text
//! rotor -> bearing -> controller -> closed_loop -> excitation -> analysis / simulation
//!       -> correlation -> neural -> residual -> fault -> diagnosis
//! ```
//!
//! [`linalg`] serves them all; [`record`] (files), [`config`] (the TOML rig file) and [`study`]
//! (the paper's Tables 3-5) sit on top. A [`rig::Rig`] is built from a rig file or in code; its
//! closed loop gives modes and stability ([`analysis`]); [`diagnosis::train_detector`] trains the
//! networks on the healthy model and calibrates them; [`record::Record::read`] (a file) or
//! [`diagnosis::simulate_evidence`] (a simulation) reduces a record to its evidence, and
//! [`diagnosis::diagnose`] turns it into a typed [`diagnosis::Diagnosis`].
//!
//! ```
//! use ambfdi::analysis::{ModalSettings, modal_analysis};
//! use ambfdi::diagnosis::{RecordSettings, Status, diagnose, simulate_evidence, train_detector};
//! use ambfdi::fault::{apply, parse_fault};
//!
//! // The paper's reference rig (config::load(Some(path)) reads your own rig file).
//! let cfg = ambfdi::config::load(None)?;
//! let rig = &cfg.rig;
//! let cl = rig.closed_loop()?;
//! assert!(cl.stability()?.stable);
//! let modes = modal_analysis(&cl, &ModalSettings::default())?;
//! println!("lowest mode {:.1} Hz", modes.modes[0].damped_frequency_hz);
//!
//! // A detector for it (a small training set here; the default is 400 samples).
//! let mut settings = ambfdi::config::detector_settings(&cfg)?;
//! settings.training.samples = 80;
//! settings.training.candidates = 1;
//! let detector = train_detector(rig, &settings, &|_| {})?;
//!
//! // A record of the machine with the sensor of axis z4 reading 16000 instead of 19000 V/m.
//! let faulty = apply(rig, &parse_fault("sensor-gain:z4=16000")?)?;
//! let evidence = simulate_evidence(&detector, &faulty, &RecordSettings::default())?;
//! let d = diagnose(&detector, &evidence)?;
//! assert_eq!(d.status, Status::Fault);
//! assert_eq!(d.faults[0].location.to_string(), "z4");
//! println!("{d}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod linalg;

pub mod rotor;

pub mod bearing;

pub mod controller;

pub mod closed_loop;

pub mod excitation;

pub mod rig;

pub mod analysis;

pub mod simulation;

pub mod correlation;

pub mod neural;

pub mod residual;

pub mod fault;

pub mod diagnosis;

pub mod config;

/// Online monitoring: windowed decisions over a stream, CUSUM, alarms.
pub mod monitor;
pub mod record;

pub mod study;
