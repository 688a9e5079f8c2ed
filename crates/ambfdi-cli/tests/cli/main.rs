//! Integration tests that drive the real binary, in one test binary: one link instead of
//! thirteen, and the detectors several files train alike are trained once
//! ([`common::passive_detector`], [`common::active_detector`]).

mod common;

mod browser;
mod cli_active;
mod cli_commission;
mod cli_detect;
mod cli_model;
mod cli_monitor;
mod cli_physical;
mod cli_signals;
mod hostile_outputs;
mod hostile_records;
mod hostile_rigs;
mod report;
mod same_bytes;
