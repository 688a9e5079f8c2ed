//! Correlation functions estimated from data: zero-lag correlations over windows, lagged
//! correlations by FFT (paper Eq. 12; method.md section 6), line spectra of test responses and
//! averaged (Welch) spectra of a stream.

mod lagged;
mod spectra;
mod welch;
mod window;

pub use lagged::{LaggedWindows, direct as lagged_correlation_direct, lagged_correlation};
pub use spectra::{LineSpectra, LineSpectrumSink};
pub use welch::{AveragedSpectra, WelchSink};
pub use window::{WindowCorrelations, WindowedCorrelation};
