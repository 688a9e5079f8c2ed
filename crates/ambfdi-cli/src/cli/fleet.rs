//! `monitor --nats` and `publish`: the fleet on NATS JetStream (the `nats` feature); the work is
//! the `ambfdi-fleet` library's.

use std::time::Duration;

use ambfdi::monitor::MonitorSettings;
use ambfdi::record::ChannelMap;
use ambfdi_fleet::config::FleetConfig;
use ambfdi_fleet::instance::{InstanceSettings, Shutdown, run_instance};
use ambfdi_fleet::names::Names;
use ambfdi_fleet::publish::{PublishOptions, publish_record};
use ambfdi_fleet::server::connect;
use anyhow::{Context, Result, bail};

use super::args::{MonitorArgs, PublishArgs};

/// One instance of the fleet monitor, until SIGINT / SIGTERM (its leases released then).
pub fn monitor_nats(a: MonitorArgs) -> Result<()> {
    let url = a.nats.clone().unwrap_or_default();
    let names = Names::new(&a.prefix).context("--prefix")?;
    if !(a.lease_ttl.is_finite() && a.lease_ttl >= 1.0 && a.lease_ttl <= 3600.0) {
        bail!("--lease-ttl {}: expected 1 to 3600 s", a.lease_ttl);
    }
    let config = match (&a.fleet, &a.detector) {
        (Some(f), _) => FleetConfig::load(f)?,
        (None, Some(d)) => FleetConfig::single(d, a.false_alarm_hours)?,
        (None, None) => bail!("--nats needs --fleet FLEET.toml or --detector D.json"),
    };
    let monitor = MonitorSettings {
        false_alarm_hours: config.false_alarm_hours,
        ..MonitorSettings::default()
    };
    let mut settings = InstanceSettings::new(monitor);
    settings.lease_ttl = Duration::from_secs_f64(a.lease_ttl);
    let id = settings.id.clone();
    let (shutdown, rx) = Shutdown::new();
    super::interrupt::on_first_signal(Box::new(move || shutdown.trigger()));
    eprintln!(
        "instance {id}: {url}, prefix {}: {} machine(s) listed{}",
        names.prefix(),
        config.machines.len(),
        if config.watches_any() {
            ", and every other machine with the default detector"
        } else {
            ""
        }
    );
    let log_id = id.clone();
    let stats = run_instance(
        &url,
        names,
        config,
        settings,
        rx,
        Box::new(move |m| eprintln!("instance {log_id}: {m}")),
    )?;
    eprintln!(
        "instance {id}: stopped: {} leases taken, {} windows and {} alarms published ({} duplicates dropped by the server, {} windows already published)",
        stats.taken, stats.windows, stats.alarms, stats.duplicates, stats.suppressed
    );
    Ok(())
}

/// Publish a record of one machine as sample blocks.
pub fn publish_cmd(a: PublishArgs) -> Result<()> {
    let names = Names::new(&a.prefix).context("--prefix")?;
    ambfdi_fleet::names::check_machine(&a.machine).context("--machine")?;
    if !a.data.is_file() {
        bail!("--data {}: no such file", a.data.display());
    }
    let map = a.map.as_deref().map(ChannelMap::load).transpose()?;
    let options = PublishOptions {
        rows_per_block: a.rows_per_block,
        realtime: a.realtime,
    };
    let rt = tokio_runtime()?;
    let r = rt.block_on(async {
        let js = connect(&a.nats, "ambfdi publish").await?;
        publish_record(&js, &names, &a.machine, &a.data, map.as_ref(), &options).await
    })?;
    eprintln!(
        "{}: {} samples at {} Hz: {} blocks sent to {} ({} already there, {} skipped)",
        a.data.display(),
        r.samples,
        r.rate_hz,
        r.blocks,
        names.samples(&a.machine),
        r.duplicates,
        r.skipped
    );
    Ok(())
}

fn tokio_runtime() -> Result<ambfdi_fleet::Runtime> {
    ambfdi_fleet::runtime().context("starting the async runtime")
}
