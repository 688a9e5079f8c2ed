//! `bench`: reading and diagnosing records (CSV, binary, MATLAB, HDF5; a logger's record through
//! its map, and the derivation's share).

use anyhow::Result;

use super::{Bench, Better, best};
use ambfdi::config::{self, DEFAULT_RIG};
use ambfdi::rig::Rig;
use ambfdi::simulation::{RunOptions, SimulationPlan, View, run_pipelined};

pub(super) fn bench_records(
    b: &mut Bench,
    rig: &Rig,
    detector: &ambfdi::diagnosis::Detector,
) -> Result<()> {
    b.section("Records (reading and diagnosing files)");
    let labels = detector.record_channels();
    let cl = rig.closed_loop()?;
    let plan = SimulationPlan::new(&cl, &rig.excitation, &labels, View::True, 1e4)?;
    let dir = std::env::temp_dir().join(format!("ambfdi-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let secs_rec = if b.quick { 8.0 } else { 32.0 };
    let rows = (secs_rec * 1e4) as u64;
    let result = (|| -> Result<()> {
        for ext in ["csv", "bin", "mat", "h5"] {
            let path = dir.join(format!("rec.{ext}"));
            let mut w = ambfdi::record::create_writer(&path, &labels, 1e4, None)?;
            let options = RunOptions {
                seed: 2,
                n_samples: rows,
                stationary_start: true,
            };
            run_pipelined(&plan, options, w.as_mut(), &mut |_| {})?;
            w.finish()?;
            let size = std::fs::metadata(&path)?.len();
            let cols = labels.len() + 1;
            let t = best(3, || {
                let mut src = ambfdi::record::open_source(&path)?;
                let all: Vec<usize> = (0..cols).collect();
                src.stream(&all, &mut |_| Ok(ambfdi::record::Flow::Continue))?;
                Ok(())
            })?;
            let mb = size as f64 / 1e6;
            let (what, value, unit, aim) = match ext {
                "csv" => (
                    format!(
                        "CSV read and parsed ({secs_rec} s, {cols} columns, {mb:.0} MB): rows/s"
                    ),
                    rows as f64 / t / 1e6,
                    "M rows/s",
                    2.0,
                ),
                _ => (
                    format!("{ext} read ({secs_rec} s, {cols} columns, {mb:.0} MB): values/s"),
                    (rows * cols as u64) as f64 / t / 1e6,
                    "M values/s",
                    20.0,
                ),
            };
            b.figure(
                &what,
                value,
                unit,
                format!("{value:.2} {unit}"),
                Some(aim),
                Better::Higher,
                "",
            );
            if ext == "csv" || ext == "bin" {
                let hour = diagnosed_hour(&path, detector, &Default::default(), secs_rec)?;
                b.figure(
                    &format!("an hour of 10 kHz data diagnosed from {ext} (extrapolated)"),
                    hour,
                    "s",
                    format!("{hour:.1} s"),
                    (ext == "bin").then_some(30.0),
                    Better::Lower,
                    "",
                );
            }
        }
        bench_logger_record(b, rig, detector, &dir, secs_rec)?;
        Ok(())
    })();
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// Seconds to read and diagnose an hour of such records, extrapolated from one of `secs_rec` s.
fn diagnosed_hour(
    path: &std::path::Path,
    detector: &ambfdi::diagnosis::Detector,
    options: &ambfdi::record::ReadOptions,
    secs_rec: f64,
) -> Result<f64> {
    let t = best(2, || {
        let record = ambfdi::record::Record::read(path, detector, options)?;
        ambfdi::diagnosis::diagnose(detector, &record)?;
        Ok(())
    })?;
    Ok(3600.0 * t / secs_rec)
}

/// A logger's record (sensor volts, coil milliamperes, a keyphasor) read through its channel
/// map: the controller states and velocities derived, against the same record with them logged.
fn bench_logger_record(
    b: &mut Bench,
    rig: &Rig,
    detector: &ambfdi::diagnosis::Detector,
    dir: &std::path::Path,
    secs_rec: f64,
) -> Result<()> {
    use ambfdi::record::{ChannelMap, PhysicalLayout, ReadOptions};
    let cl = rig.closed_loop()?;
    let layout = PhysicalLayout::of(
        &cl,
        &[],
        &ambfdi::config::detector_settings(&config::parse(DEFAULT_RIG, "reference")?)?
            .measured_extra,
    );
    let plan = SimulationPlan::new(&cl, &rig.excitation, &layout.signals(), View::Sensor, 1e4)?;
    let path = dir.join("logger.csv");
    let mut w = layout.writer(&path, rig.speed)?;
    let options = RunOptions {
        seed: 2,
        n_samples: (secs_rec * 1e4) as u64,
        stationary_start: true,
    };
    run_pipelined(&plan, options, &mut w, &mut |_| {})?;
    w.finish()?;
    let map = ChannelMap::parse(&layout.map_text(), "the logger's map")?;
    let read = ReadOptions {
        map: Some(map),
        ..Default::default()
    };
    let logger = diagnosed_hour(&path, detector, &read, secs_rec)?;
    b.figure(
        "an hour of a logger's CSV diagnosed through its map (states derived)",
        logger,
        "s",
        format!("{logger:.1} s"),
        None,
        Better::Lower,
        "",
    );
    let derivation = derivation_hour(rig, detector, secs_rec)?;
    let share = 100.0 * derivation / logger;
    b.figure(
        "  of which deriving controller states and velocities, share",
        share,
        "%",
        format!("{share:.1} %"),
        Some(20.0),
        Better::Lower,
        &format!("({derivation:.1} s per hour of record)"),
    );
    Ok(())
}

/// Seconds to derive an hour of the detector's channels from sensor outputs and probes held in
/// memory (the derivation alone: no parsing, no evidence).
fn derivation_hour(
    rig: &Rig,
    detector: &ambfdi::diagnosis::Detector,
    secs_rec: f64,
) -> Result<f64> {
    use ambfdi::simulation::{Derivation, DerivingSink, FanOut, SampleSink, VecSink};
    let cl = rig.closed_loop()?;
    let mut inputs: Vec<String> = cl
        .axes()
        .iter()
        .map(|a| format!("sensor:{}", a.id.label()))
        .collect();
    inputs.extend(["y3".to_string(), "z3".to_string()]);
    let plan = SimulationPlan::new(&cl, &rig.excitation, &inputs, View::Sensor, 1e4)?;
    let mut rec = VecSink::default();
    let options = RunOptions {
        seed: 3,
        n_samples: (secs_rec * 1e4) as u64,
        stationary_start: true,
    };
    run_pipelined(&plan, options, &mut rec, &mut |_| {})?;
    let outputs = detector.record_channels();
    let t = best(2, || {
        let d = Derivation::plan(&cl, &inputs, &outputs, 1e4)?;
        let mut none = FanOut(Vec::new());
        let mut sink = DerivingSink::new(d, &mut none);
        for (k, y) in rec.y.iter().enumerate() {
            sink.accept(k as u64, rec.t[k], y)?;
        }
        sink.finish()?;
        Ok(())
    })?;
    Ok(3600.0 * t / secs_rec)
}
