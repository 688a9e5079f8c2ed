//! Correlation functions estimated from data: zero-lag correlations over windows, and lagged
//! correlations by FFT (paper Eq. 12; method.md section 6).

mod lagged;
mod spectra;
mod window;

pub use lagged::{LaggedWindows, direct as lagged_correlation_direct, lagged_correlation};
pub use spectra::{LineSpectra, LineSpectrumSink};
pub use window::{WindowCorrelations, WindowedCorrelation};
