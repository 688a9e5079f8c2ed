//! The `ambfdi` command line, its HTML report and its figures: a layer on top of the `ambfdi`
//! library that parses arguments, prints, plots and writes files, and holds no domain logic.

pub mod cli;
pub mod plot;
pub mod report;
