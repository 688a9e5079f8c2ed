//! ambfdi: model-based fault detection and isolation for flexible rotors on active magnetic
//! bearings, after Silva & Pederiva, "Electrical Fault Detection in a Rotor Supported by Active
//! Magnetic Bearing". Conventions: `docs/method.md`.
//!
//! The modules follow the pipeline, with arrows one way:
//! `rotor -> bearing -> controller -> closed_loop -> excitation -> analysis / simulation ->
//! correlation -> neural -> residual -> fault -> diagnosis`; `config`, the reports and the plots sit on top.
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

pub mod record;

pub mod study;
