//! `rig`: print the embedded rig file, or check one by building everything `simulate` and `train`
//! build from it; and those shared steps, so that a rig file `rig check` calls valid is one they
//! accept.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use super::args::RigArgs;
use super::model::load_path;
use ambfdi::analysis::InjectionDesign;
use ambfdi::closed_loop::ClosedLoop;
use ambfdi::config::{self, RigConfig};
use ambfdi::diagnosis::DetectorSettings;
use ambfdi::fault::Fault;
use ambfdi::residual::{
    AxisEquations, CorrRef, MeasurementSet, NetworkSpec, generate_training_set, paper_networks,
};
use ambfdi::rig::{Rig, rpm_to_rad_s};
use ambfdi::simulation::{
    ChannelKind, RunOptions, SimulationPlan, VecSink, View, default_channel_labels, run,
};

/// The closed loop of `rig`, stable, or an error naming the rig file (and `what` was built, when
/// it is not the file's rig as written).
pub fn stable_loop(cfg: &RigConfig, rig: &Rig, what: &str) -> Result<ClosedLoop> {
    let place = || {
        if what.is_empty() {
            cfg.source_name.clone()
        } else {
            format!("{}, {what}", cfg.source_name)
        }
    };
    let cl = rig.closed_loop().with_context(place)?;
    cl.require_stable().with_context(place)?;
    Ok(cl)
}

/// The rig file's `[[fault]]` tables and the command line's faults, applied to `base`.
pub fn faulty_rig(cfg: &RigConfig, base: &Rig, cli: &[String]) -> Result<(Vec<Fault>, Rig)> {
    let mut faults = config::faults(cfg)?;
    for f in cli {
        faults.extend(ambfdi::fault::parse_fault(f)?);
    }
    let rig = ambfdi::fault::apply(base, &faults)
        .with_context(|| format!("{}: [[fault]] and --fault", cfg.source_name))?;
    Ok((faults, rig))
}

/// The tables `rig check`, `simulate` and `train` all check, whichever of them they use: the
/// faults (applied to the rig), the detector, measurement, injection and simulation tables; so a
/// rig file is valid for the three alike.
pub fn check_tables(cfg: &RigConfig) -> Result<DetectorSettings> {
    faulty_rig(cfg, &cfg.rig, &[])?;
    config::simulation_defaults(cfg)?;
    let s = config::detector_settings(cfg)?;
    let cl = cfg
        .rig
        .closed_loop()
        .with_context(|| cfg.source_name.clone())?;
    for l in &s.measured_extra {
        if cl.state_index(l).is_none() {
            bail!(
                "{}: [measurement] extra: `{l}` is not a state of this rig",
                cfg.source_name
            );
        }
    }
    Ok(s)
}

/// What `train` builds before its first training sample: the closed loop at the operating speed
/// and across the training speeds, the measurement, the networks, the test signals at the
/// calibration rate, and two training samples. Returns the networks' names.
pub fn check_training(cfg: &RigConfig, s: &DetectorSettings) -> Result<Vec<String>> {
    let place = format!("{}: [detector]", cfg.source_name);
    s.training.validate().with_context(|| place.clone())?;
    s.calibration.validate().with_context(|| place.clone())?;
    let rig = &cfg.rig;
    let cl = stable_loop(cfg, rig, "")?;
    let band = s.training.speed_range(rig);
    for k in 0..=4 {
        let rpm = band[0] + (band[1] - band[0]) * k as f64 / 4.0;
        let at = rig.closed_loop_at(rpm_to_rad_s(rpm))?;
        at.require_stable().with_context(|| {
            format!(
                "{}: the training speeds {:.1}..{:.1} rpm ([detector] speed_rpm, default the operating speed +-10 %): at {rpm:.1} rpm",
                cfg.source_name, band[0], band[1]
            )
        })?;
    }
    let measured = MeasurementSet::default_for(&cl, &s.measured_extra);
    let mut specs: Vec<NetworkSpec> = Vec::new();
    if !s.no_paper_networks {
        for axis in rig.amb_axes() {
            let eqs = AxisEquations::derive(&cl, axis, &measured)?;
            specs.extend(paper_networks(&eqs, &cl));
        }
    }
    for n in &s.user_networks {
        if specs.iter().any(|x| x.name == n.name) {
            bail!(
                "{}: [[network]] name `{}` is used twice",
                cfg.source_name,
                n.name
            );
        }
        specs.push(n.clone());
    }
    if specs.is_empty() {
        bail!(
            "{}: no networks to train (the rig has no AMB axis, or paper_networks = false without [[network]])",
            cfg.source_name
        );
    }
    let mut corrs: Vec<CorrRef> = Vec::new();
    for n in &specs {
        n.validate(&cl, &measured.labels)
            .with_context(|| format!("{}: [[network]]", cfg.source_name))?;
        for c in n.correlations() {
            if !corrs.contains(&c) {
                corrs.push(c);
            }
        }
    }
    let signals = match &s.injection {
        Some(inj) => {
            ambfdi::analysis::design_injection(&cl, &rig.excitation, inj, s.calibration.rate_hz)
                .with_context(|| {
                    format!(
                        "{}: [injection] at the detector's rate {} Hz",
                        cfg.source_name, s.calibration.rate_hz
                    )
                })?
                .signals
        }
        None => vec![],
    };
    let mut few = s.training.clone();
    few.samples = 10;
    generate_training_set(rig, &corrs, &few, 0, 2, &|| {}, &signals)
        .with_context(|| format!("{}: training samples", cfg.source_name))?;
    Ok(specs.into_iter().map(|n| n.name).collect())
}

/// What `simulate` builds with the rig file's faults and `[simulation]` table: the faulty closed
/// loop, the test signals at the simulation rate, the plan of the default channels, and a few
/// samples. Returns the number of channels.
pub fn check_simulation(cfg: &RigConfig) -> Result<usize> {
    let sim = config::simulation_defaults(cfg)?;
    let base = &cfg.rig;
    let (_, rig) = faulty_rig(cfg, base, &[])?;
    let cl = stable_loop(
        cfg,
        &rig,
        "the closed loop with the [[fault]] tables applied",
    )?;
    let injection = config::injection_settings(cfg, &[], None)?;
    let design = match &injection {
        Some(s) => Some(
            ambfdi::analysis::design_injection(
                &stable_loop(cfg, base, "")?,
                &base.excitation,
                s,
                sim.rate_hz,
            )
            .with_context(|| {
                format!(
                    "{}: [injection] at the simulation rate {} Hz",
                    cfg.source_name, sim.rate_hz
                )
            })?,
        ),
        None => None,
    };
    let labels = simulation_labels(None, &cl, design.as_ref());
    let signals = design.map(|d| d.signals).unwrap_or_default();
    let plan = SimulationPlan::with_injection(
        &cl,
        &rig.excitation,
        &labels,
        View::True,
        sim.rate_hz,
        &signals,
    )
    .with_context(|| format!("{}: the simulation", cfg.source_name))?;
    let options = RunOptions {
        seed: sim.seed,
        n_samples: 4,
        stationary_start: true,
    };
    run(&plan, options, &mut VecSink::default(), &mut |_| {})
        .with_context(|| format!("{}: the simulation", cfg.source_name))?;
    Ok(labels.len())
}

/// Resolve `--channels`.
pub fn channel_labels(spec: Option<&str>, cl: &ambfdi::closed_loop::ClosedLoop) -> Vec<String> {
    match spec {
        None => default_channel_labels(cl),
        Some("all") => cl.state_labels().to_vec(),
        Some(list) => list
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect(),
    }
}

/// The channels `simulate` writes: `--channels` (or the default ones) and, with test signals and
/// no `--channels`, the commands, coil currents and test signals of the AMB axes.
pub fn simulation_labels(
    spec: Option<&str>,
    cl: &ambfdi::closed_loop::ClosedLoop,
    design: Option<&InjectionDesign>,
) -> Vec<String> {
    let mut labels = channel_labels(spec, cl);
    if let (Some(d), None) = (design, spec) {
        for ax in cl.axes() {
            labels.push(ChannelKind::Command.label(ax.id));
            labels.push(ChannelKind::CoilCurrent.label(ax.id));
        }
        for s in &d.signals {
            labels.push(ChannelKind::TestSignal.label(s.axis));
        }
    }
    labels
}

/// The rig file of `rig check`: the positional one or `--config` (not both, unless the same).
fn check_path(a: &RigArgs) -> Result<Option<PathBuf>> {
    match (&a.file, &a.config.config) {
        (Some(f), Some(c)) if f != c => bail!(
            "rig check: two rig files, {} and --config {}; give one",
            f.display(),
            c.display()
        ),
        (Some(f), _) => Ok(Some(f.clone())),
        (None, c) => Ok(c.clone()),
    }
}

pub fn rig(a: RigArgs) -> Result<()> {
    if a.action == "from-ross" {
        return super::ross::from_ross_cmd(&a);
    }
    if let Some(out) = &a.out {
        bail!(
            "--out {}: only `rig from-ross` writes a file (rig {} prints to standard output)",
            out.display(),
            a.action
        );
    }
    if a.action == "default" {
        if let Some(f) = a.file.as_ref().or(a.config.config.as_ref()) {
            bail!(
                "rig default prints the embedded rig file and reads none; to check {}, run `ambfdi rig check {}`",
                f.display(),
                f.display()
            );
        }
        print!("{}", config::DEFAULT_RIG);
        return Ok(());
    }
    let cfg = load_path(check_path(&a)?.as_deref())?;
    let r = &cfg.rig;
    let settings = check_tables(&cfg)?;
    let stability = stable_loop(&cfg, r, "")?.require_stable()?;
    let networks = check_training(&cfg, &settings)?;
    let channels = check_simulation(&cfg)?;
    let faults = config::faults(&cfg)?;
    println!("{}: {}", cfg.source_name, r.name);
    println!(
        "  {} nodes, {} elements, {} discs, {} bearings ({} AMB axes), {:.6} kg",
        r.rotor.n_nodes(),
        r.rotor.elements.len(),
        r.rotor.discs.len(),
        r.bearings.len(),
        r.amb_axes().len(),
        r.rotor.total_mass()
    );
    let band = settings.training.speed_range(r);
    println!(
        "  speed {} rpm: closed loop stable (largest real part {:.4e} 1/s), also over the training speeds {:.1}..{:.1} rpm",
        r.speed_rpm(),
        stability.worst[0],
        band[0],
        band[1]
    );
    println!(
        "  detector: {} networks ({}){}",
        networks.len(),
        networks.join(", "),
        match &settings.injection {
            Some(s) => format!(
                ", test signals on {}",
                s.axes
                    .iter()
                    .map(|a| a.label())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            None => String::new(),
        }
    );
    println!(
        "  simulate: {channels} default channels{}",
        if faults.is_empty() {
            String::new()
        } else {
            format!(
                ", faults {}",
                faults
                    .iter()
                    .map(|f| f.to_grammar())
                    .collect::<Vec<_>>()
                    .join(" ")
            )
        }
    );
    println!("  the rig file is valid: model, simulate and train build it");
    Ok(())
}
