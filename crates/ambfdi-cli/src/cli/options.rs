//! Options several subcommands share: the view, the window, the speed, the channel map.

use ambfdi::record::ChannelMap;
use ambfdi::simulation::View;
use anyhow::{Context, Result, bail};

/// `--view`.
pub fn view_arg(s: &str) -> Result<View> {
    View::parse(s).with_context(|| format!("--view {s}: expected `true` or `sensor`"))
}

/// `--view`, when given.
pub fn view_option(v: &Option<String>) -> Result<Option<View>> {
    v.as_deref().map(view_arg).transpose()
}

/// `--window`, checked.
pub fn window_option(w: Option<f64>) -> Result<Option<f64>> {
    match w {
        Some(w) if !(w.is_finite() && w > 0.0) => {
            bail!("--window {w}: the window must be a positive duration (s)")
        }
        w => Ok(w),
    }
}

/// `--speed`, checked.
pub fn speed_option(s: Option<f64>) -> Result<Option<f64>> {
    match s {
        Some(s) if !(s.is_finite() && s > 0.0) => {
            bail!("--speed {s}: the speed must be a positive number of rpm")
        }
        s => Ok(s),
    }
}

/// `--map`, loaded.
pub fn map_option(p: &Option<std::path::PathBuf>) -> Result<Option<ChannelMap>> {
    p.as_deref()
        .map(ChannelMap::load)
        .transpose()
        .map_err(Into::into)
}
