//! `rig from-ross`: a rotor saved by ROSS as a rig file.

use anyhow::{Context, Result, bail};

use super::args::RigArgs;
use ambfdi::config;
use ambfdi::record::write_atomic;

pub fn from_ross_cmd(a: &RigArgs) -> Result<()> {
    let Some(path) = &a.file else {
        bail!("rig from-ross needs the ROSS rotor file: ambfdi rig from-ross ROTOR.toml");
    };
    if let Some(out) = &a.out {
        super::guard::output_file(
            "--out",
            out,
            true,
            &[("the ROSS rotor file", path.as_path())],
        )?;
    }
    let text = config::read_bounded(path)?;
    let json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let c = config::from_ross(&text, json, &path.display().to_string())?;
    // The converted file must be a valid rig file.
    let cfg = config::parse(&c.toml, "the converted rig file")?;
    match a.out.as_ref().filter(|o| !ambfdi::record::is_stdout(o)) {
        Some(out) => {
            write_atomic(out, c.toml.as_bytes())
                .with_context(|| format!("writing {}", out.display()))?;
            eprintln!(
                "wrote {} ({} shaft elements, {} discs, {} bearings, {} AMB axes)",
                out.display(),
                cfg.rig.rotor.elements.len(),
                cfg.rig.rotor.discs.len(),
                cfg.rig.bearings.len(),
                cfg.rig.amb_axes().len()
            );
        }
        None => print!("{}", c.toml),
    }
    for n in &c.notes {
        eprintln!("not carried over: {n}");
    }
    Ok(())
}
