//! Figures of a rig, a detector, a record and a study, each as SVG and PNG: Campbell diagram,
//! mode shapes, unbalance response, bearing signals, orbits and spectra, trends over a record,
//! MSD bar charts and the passive and active fault signatures.
//!
//! A layer on top of the numerical modules: each figure is a function of plain data (the
//! library's result structs or slices) returning a [`Figure`] in memory; nothing below this layer
//! depends on it. Rendering needs no system library: plotters' pure-Rust bitmap and SVG backends,
//! the DejaVu Sans font embedded in the binary, and a pure-Rust PNG encoder.

mod active_signature;
mod backend;
mod bars;
mod campbell;
mod modes;
mod signals;
mod signature;
mod spectrum;
pub mod style;
mod trend;
mod unbalance;

pub use active_signature::{CONCLUSION_LABEL, TEST_FAULT_LABEL, active_signature_figure};
pub use backend::{
    FIGURE_HEIGHT, FIGURE_WIDTH, Figure, PlotError, SVG_FONT_FAMILY, TALL_FIGURE_HEIGHT,
};
pub use bars::{CASE_LABEL, MSD_LABEL, MsdCase, MsdPanel, msd_bars_figure};
pub use campbell::{
    API_LOG_DECREMENT, CampbellOptions, DAMPING_LABEL, FREQUENCY_LABEL, SPEED_LABEL,
    campbell_figure,
};
pub use modes::{ModeCurve, POSITION_LABEL, SHAPE_LABEL, mode_shapes_figure, whirl_profiles};
pub use signals::{
    BearingChannels, DISPLACEMENT_LABEL, ORBIT_Y_LABEL, ORBIT_Z_LABEL, TIME_LABEL, Trace,
    orbits_figure, signals_figure,
};
pub use signature::{FAULT_LABEL, NETWORK_LABEL, RATIO_LABEL, ratio_colour, signature_figure};
pub use spectrum::{SPECTRUM_FREQUENCY_LABEL, SpectrumMarks, SpectrumPanel, spectrum_figure};
pub use trend::{
    DEVIATION_LABEL, EstimateTrend, MsdTrend, RECORD_TIME_LABEL, WINDOW_MSD_LABEL, trend_figure,
};
/// The axis labels of categorical axes (cases, faults, networks): no unit. Every other axis label
/// ends with its unit in parentheses.
pub const CATEGORY_LABELS: [&str; 5] = [
    CASE_LABEL,
    FAULT_LABEL,
    NETWORK_LABEL,
    TEST_FAULT_LABEL,
    CONCLUSION_LABEL,
];

pub use unbalance::{
    AMPLITUDE_LABEL, AMPLITUDE_PK_PK_LABEL, Amplitude, PHASE_LABEL, unbalance_figure,
};
