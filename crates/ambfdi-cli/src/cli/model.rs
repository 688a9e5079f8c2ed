//! `rig`, `model` and `campbell`.

use anyhow::{Context, Result, bail};
use serde_json::json;

use super::args::{CampbellArgs, ConfigArg, ModelArgs, RigArgs};
use super::output::{json_text, rows};
use ambfdi::analysis::{self, ModalSettings, Whirl};
use ambfdi::bearing::Bearing;
use ambfdi::config::{self, RigConfig};
use ambfdi::record::write_atomic;
use ambfdi::rig::rpm_to_rad_s;

/// Load the rig file named by `--config` (or the default).
pub fn load(c: &ConfigArg) -> Result<RigConfig> {
    Ok(config::load(c.config.as_deref())?)
}

/// Check a CLI speed.
pub fn speed_arg(speed: Option<f64>, default_rad_s: f64) -> Result<f64> {
    match speed {
        None => Ok(default_rad_s),
        Some(rpm) if rpm.is_finite() && rpm >= 0.0 => Ok(rpm_to_rad_s(rpm)),
        Some(rpm) => bail!("--speed {rpm}: the speed must be finite and >= 0 rpm"),
    }
}

pub fn rig(a: RigArgs) -> Result<()> {
    match a.action.as_str() {
        "default" => {
            print!("{}", config::DEFAULT_RIG);
            Ok(())
        }
        "from-ross" => super::ross::from_ross_cmd(&a),
        _ => {
            let cfg = load(&a.config)?;
            let r = &cfg.rig;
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
            println!("  speed {} rpm", r.speed_rpm());
            println!("  the rig file is valid");
            Ok(())
        }
    }
}

pub fn model(a: ModelArgs) -> Result<()> {
    let cfg = load(&a.config)?;
    let speed = speed_arg(a.speed, cfg.rig.speed)?;
    let cl = cfg.rig.closed_loop_at(speed)?;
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
    }
    let m = analysis::modal_analysis(&cl, &ModalSettings::default())?;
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
    println!("  mode  natural Hz    damped Hz    damping   whirl     mech");
    for (i, md) in m.modes.iter().enumerate() {
        println!(
            "  {:>4}  {:>10.3}  {:>11.3}  {:>9.5}   {:<8}  {:>4.0}%",
            i + 1,
            md.natural_frequency_hz,
            md.damped_frequency_hz,
            md.damping_ratio,
            match md.whirl {
                Whirl::Forward => "forward",
                Whirl::Backward => "backward",
            },
            100.0 * md.mechanical_fraction
        );
    }
    println!(
        "  (mech: share of the eigenvector in the rotor's displacements; low values are controller modes)"
    );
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
