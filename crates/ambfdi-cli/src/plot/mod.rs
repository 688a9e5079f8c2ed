//! Figures of a rig, a detector and a study, each as SVG and PNG: Campbell diagram, mode shapes,
//! unbalance response, bearing signals and orbits, MSD bar charts and the fault signature matrix.
//!
//! A layer on top of the numerical modules: each figure is a function of plain data (the
//! library's result structs or slices) returning a [`Figure`] in memory; nothing below this layer
//! depends on it. Rendering needs no system library: plotters' pure-Rust bitmap and SVG backends,
//! the DejaVu Sans font embedded in the binary, and a pure-Rust PNG encoder.

mod backend;
mod bars;
mod campbell;
mod modes;
mod signals;
mod signature;
pub mod style;
mod unbalance;

pub use backend::{FIGURE_HEIGHT, FIGURE_WIDTH, Figure, PlotError, TALL_FIGURE_HEIGHT};
pub use bars::{CASE_LABEL, MSD_LABEL, MsdCase, MsdPanel, msd_bars_figure};
pub use campbell::{CampbellOptions, DAMPING_LABEL, FREQUENCY_LABEL, SPEED_LABEL, campbell_figure};
pub use modes::{POSITION_LABEL, SHAPE_LABEL, mode_shapes_figure, whirl_profiles};
pub use signals::{
    BearingChannels, DISPLACEMENT_LABEL, ORBIT_Y_LABEL, ORBIT_Z_LABEL, TIME_LABEL, Trace,
    orbits_figure, signals_figure,
};
pub use signature::{FAULT_LABEL, NETWORK_LABEL, RATIO_LABEL, ratio_colour, signature_figure};
pub use unbalance::{AMPLITUDE_LABEL, PHASE_LABEL, unbalance_figure};
