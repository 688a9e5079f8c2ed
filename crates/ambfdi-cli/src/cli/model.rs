//! `rig`, `model` and `campbell`.

use anyhow::{Context, Result, bail};
use serde_json::json;

use super::args::{CampbellArgs, ConfigArg, ModelArgs};
use super::output::{json_text, rows};
use ambfdi::analysis::{self, ModalSettings, Whirl};
use ambfdi::bearing::Bearing;
use ambfdi::config::{self, RigConfig};
use ambfdi::record::write_atomic;
use ambfdi::rig::rpm_to_rad_s;

/// Load the rig file named by `--config` (or the default).
pub fn load(c: &ConfigArg) -> Result<RigConfig> {
    load_path(c.config.as_deref())
}

/// A closed loop of more states than this takes seconds to build and analyse: say so.
const SLOW_STATES: usize = 600;

/// Load a rig file (or the default), saying on stderr when its model is large.
pub fn load_path(path: Option<&std::path::Path>) -> Result<RigConfig> {
    let cfg = config::load(path)?;
    let r = &cfg.rig;
    let states = 8 * r.rotor.n_nodes()
        + r.bearings
            .iter()
            .map(|b| match b {
                Bearing::Magnetic(m) => 2 * m.controller.order(),
                Bearing::Linear(_) => 0,
            })
            .sum::<usize>();
    if states > SLOW_STATES {
        eprintln!(
            "note: {}: a closed loop of {states} states ({} shaft elements); building and analysing it takes a while",
            cfg.source_name,
            r.rotor.elements.len()
        );
    }
    Ok(cfg)
}

/// Check a CLI speed.
pub fn speed_arg(speed: Option<f64>, default_rad_s: f64) -> Result<f64> {
    match speed {
        None => Ok(default_rad_s),
        Some(rpm) if rpm.is_finite() && rpm >= 0.0 => Ok(rpm_to_rad_s(rpm)),
        Some(rpm) => bail!("--speed {rpm}: the speed must be finite and >= 0 rpm"),
    }
}

pub fn model(a: ModelArgs) -> Result<()> {
    if let Some(path) = &a.export {
        let inputs: Vec<(&str, &std::path::Path)> = a
            .config
            .config
            .iter()
            .map(|c| ("--config", c.as_path()))
            .collect();
        super::guard::output_file("--export", path, true, &inputs)?;
    }
    let cfg = load(&a.config)?;
    let speed = speed_arg(a.speed, cfg.rig.speed)?;
    let cl = cfg
        .rig
        .closed_loop_at(speed)
        .with_context(|| cfg.source_name.clone())?;
    if let Some(path) = &a.export {
        let v = json!({
            "speed_rpm": ambfdi::rig::rad_s_to_rpm(speed),
            "dof_labels": cl.dof_labels(),
            "state_labels": cl.state_labels(),
            "M": rows(cl.m()),
            "C": rows(cl.c()),
            "K": rows(cl.k()),
            "G": rows(cl.g()),
            "A": rows(cl.a()),
            "B": rows(cl.b()),
        });
        write_atomic(path, json_text(&v).as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        if ambfdi::record::is_stdout(path) {
            return Ok(());
        }
    }
    if let Some(n) = a.modes {
        return lowest_model(&cfg, speed, n, a.json);
    }
    let m = analysis::modal_analysis(&cl, &ModalSettings::default())
        .with_context(|| cfg.source_name.clone())?;
    if a.json {
        let v = json!({
            "speed_rpm": m.speed_rpm,
            "n_dof": m.n_dof,
            "n_states": m.n_states,
            "stable": m.stable,
            "max_real_part": m.max_real_part,
            "eigenvalues": m.eigenvalues,
            "modes": m.modes.iter().map(|md| json!({
                "natural_frequency_hz": md.natural_frequency_hz,
                "damped_frequency_hz": md.damped_frequency_hz,
                "damping_ratio": md.damping_ratio,
                "whirl": md.whirl,
            })).collect::<Vec<_>>(),
        });
        print!("{}", json_text(&v));
        return Ok(());
    }
    let r = &cfg.rig;
    println!("{} ({})", r.name, cfg.source_name);
    println!(
        "  rotor: {} nodes, {} shaft elements, {} discs, total mass {:.4} kg, length {:.4} m",
        r.rotor.n_nodes(),
        r.rotor.elements.len(),
        r.rotor.discs.len(),
        r.rotor.total_mass(),
        r.rotor.node_positions().last().copied().unwrap_or(0.0)
    );
    for (i, b) in r.bearings.iter().enumerate() {
        match b {
            Bearing::Linear(l) => println!(
                "  bearing {}: linear at node {}, k = {:.4e}/{:.4e} N/m, c = {:.4e}/{:.4e} N s/m (y/z)",
                i + 1,
                l.node + 1,
                l.kyy,
                l.kzz,
                l.cyy,
                l.czz
            ),
            Bearing::Magnetic(mb) => println!(
                "  bearing {}: AMB at node {}, ki = {:.4} N/A, kz = {:.1} N/m, ib = {} A, ks = {} V/m, kp = {} A/V, controller: {} (order {})",
                i + 1,
                mb.node + 1,
                mb.nominal.ki(),
                mb.nominal.kz(),
                mb.nominal.bias_current,
                mb.nominal.sensor_gain,
                mb.nominal.amplifier_gain,
                mb.controller_kind,
                mb.controller.order()
            ),
        }
    }
    println!(
        "  closed loop at {:.1} rpm: {} DOF, {} states",
        m.speed_rpm, m.n_dof, m.n_states
    );
    if m.stable {
        println!("  STABLE: largest real part {:.6e} 1/s", m.max_real_part);
    } else {
        let worst = m
            .eigenvalues
            .iter()
            .max_by(|a, b| a[0].total_cmp(&b[0]))
            .copied()
            .unwrap_or([f64::NAN, f64::NAN]);
        println!(
            "  NOT STABLE: eigenvalue {:.6e} {:+.6e}j has the largest real part",
            worst[0], worst[1]
        );
    }
    println!();
    print_modes(&m.modes, true);
    Ok(())
}

/// The mode table; `mech` adds the mechanical share of each eigenvector.
fn print_modes(modes: &[analysis::Mode], mech: bool) {
    println!(
        "  mode  natural Hz    damped Hz    damping   whirl{}",
        if mech { "     mech" } else { "" }
    );
    for (i, md) in modes.iter().enumerate() {
        let share = if mech {
            format!("  {:>4.0}%", 100.0 * md.mechanical_fraction)
        } else {
            String::new()
        };
        println!(
            "  {:>4}  {:>10.3}  {:>11.3}  {:>9.5}   {:<8}{share}",
            i + 1,
            md.natural_frequency_hz,
            md.damped_frequency_hz,
            md.damping_ratio,
            match md.whirl {
                Whirl::Forward => "forward",
                Whirl::Backward => "backward",
            },
        );
    }
    if mech {
        println!(
            "  (mech: share of the eigenvector in the rotor's displacements; low values are controller modes)"
        );
    }
}

/// The `n` lowest oscillatory modes at `speed` (rad/s) by shift-invert Arnoldi.
fn lowest_at(cfg: &RigConfig, speed: f64, n: usize) -> Result<analysis::LowestModes> {
    if n == 0 {
        bail!("--modes 0: ask for at least one mode");
    }
    let r = &cfg.rig;
    let s = ambfdi::closed_loop::LoopStructure::new(&r.rotor, &r.bearings, speed)?;
    let settings = analysis::LowestModesSettings {
        n_modes: n,
        ..Default::default()
    };
    Ok(analysis::lowest_modes(&s, &settings)?)
}

/// `model --modes N`.
fn lowest_model(cfg: &RigConfig, speed: f64, n: usize, json: bool) -> Result<()> {
    let r = &cfg.rig;
    let low = lowest_at(cfg, speed, n)?;
    let n_dof = 4 * r.rotor.n_nodes();
    if json {
        let v = json!({
            "speed_rpm": ambfdi::rig::rad_s_to_rpm(speed),
            "n_dof": n_dof,
            "lowest_modes": n,
            "stability_checked": false,
            "modes": low.modes.iter().map(|md| json!({
                "natural_frequency_hz": md.natural_frequency_hz,
                "damped_frequency_hz": md.damped_frequency_hz,
                "damping_ratio": md.damping_ratio,
                "whirl": md.whirl,
            })).collect::<Vec<_>>(),
        });
        print!("{}", json_text(&v));
        return Ok(());
    }
    println!("{} ({})", r.name, cfg.source_name);
    println!(
        "  closed loop at {:.1} rpm: {n_dof} DOF; the {} lowest modes (shift-invert Arnoldi, {} operator applications); stability not checked (run without --modes for every eigenvalue)",
        ambfdi::rig::rad_s_to_rpm(speed),
        low.modes.len(),
        low.operator_applications
    );
    println!();
    print_modes(&low.modes, false);
    Ok(())
}

pub fn campbell(a: CampbellArgs) -> Result<()> {
    let cfg = load(&a.config)?;
    let parts: Vec<&str> = a.speeds.split(':').collect();
    if parts.len() != 3 {
        bail!(
            "--speeds {}: expected FROM:TO:STEP in rpm, e.g. 0:3600:100",
            a.speeds
        );
    }
    let num = |s: &str, what: &str| -> Result<f64> {
        s.trim()
            .parse::<f64>()
            .with_context(|| format!("--speeds {}: {what} `{s}` is not a number", a.speeds))
    };
    let speeds = analysis::speed_range(
        num(parts[0], "FROM")?,
        num(parts[1], "TO")?,
        num(parts[2], "STEP")?,
    )?;
    if let Some(n) = a.modes {
        return lowest_campbell(&cfg, &speeds, n, a.json);
    }
    let c = analysis::campbell(&cfg.rig, &speeds, false)?;
    if a.json {
        print!("{}", json_text(&serde_json::to_value(&c)?));
        return Ok(());
    }
    for p in &c.points {
        println!(
            "{:>8.1} rpm  {}  max Re {:+.4e}",
            p.speed_rpm,
            if p.stable { "stable  " } else { "UNSTABLE" },
            p.max_real_part
        );
        for md in p
            .modes
            .iter()
            .filter(|m| m.mechanical_fraction > 1e-3)
            .take(12)
        {
            println!(
                "      {:>10.3} Hz  zeta {:>8.5}  {:?}",
                md.damped_frequency_hz, md.damping_ratio, md.whirl
            );
        }
    }
    Ok(())
}

/// `campbell --modes N`: the lowest modes at each speed.
fn lowest_campbell(cfg: &RigConfig, speeds: &[f64], n: usize, json: bool) -> Result<()> {
    use rayon::prelude::*;
    let points: Result<Vec<(f64, analysis::LowestModes)>> = speeds
        .par_iter()
        .map(|&rpm| Ok((rpm, lowest_at(cfg, rpm_to_rad_s(rpm), n)?)))
        .collect();
    let points = points?;
    if json {
        let v = json!({
            "lowest_modes": n,
            "stability_checked": false,
            "points": points.iter().map(|(rpm, low)| json!({
                "speed_rpm": rpm,
                "modes": low.modes,
            })).collect::<Vec<_>>(),
        });
        print!("{}", json_text(&v));
        return Ok(());
    }
    for (rpm, low) in &points {
        println!(
            "{rpm:>8.1} rpm  the {} lowest modes (stability not checked)",
            low.modes.len()
        );
        for md in &low.modes {
            println!(
                "      {:>10.3} Hz  zeta {:>8.5}  {:?}",
                md.damped_frequency_hz, md.damping_ratio, md.whirl
            );
        }
    }
    Ok(())
}
