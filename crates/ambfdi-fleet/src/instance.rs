//! One of N interchangeable instances: announces itself, takes its share of the machines'
//! leases, holds each on its own task, hands extra machines over when more instances are live.

use std::cell::{Cell, RefCell};
use std::collections::{BTreeMap, BTreeSet};
use std::rc::Rc;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ambfdi::monitor::MonitorSettings;
use async_nats::jetstream::{self, kv, stream};
use futures_util::StreamExt;
use tokio::sync::watch;

use crate::FleetError;
use crate::config::FleetConfig;
use crate::holder::{Ended, hold};
use crate::lease::Lease;
use crate::machine::Baselines;
use crate::names::Names;
use crate::server::{connect, ensure_bucket, ensure_output_streams, ensure_samples_stream};

/// Settings of an instance.
#[derive(Debug, Clone)]
pub struct InstanceSettings {
    /// This instance's name in the leases (unique among the live instances).
    pub id: String,
    /// Lease time to live: a dead instance's machines are taken over after this long. Fixed
    /// when the fleet's buckets are created (by the first instance).
    pub lease_ttl: Duration,
    /// How often the instance looks for machines and instances.
    pub poll: Duration,
    /// The monitors' settings.
    pub monitor: MonitorSettings,
}

impl InstanceSettings {
    /// The defaults: a 10 s lease, a look every second, a name from the host and process.
    pub fn new(monitor: MonitorSettings) -> Self {
        let host = std::fs::read_to_string("/etc/hostname")
            .map(|h| h.trim().to_string())
            .unwrap_or_default();
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let id: String = format!("{host}-{}-{nanos:x}", std::process::id())
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        InstanceSettings {
            id,
            lease_ttl: Duration::from_secs(10),
            poll: Duration::from_secs(1),
            monitor,
        }
    }
}

/// What an instance did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Stats {
    /// Window results published (stored by the server or dropped as duplicates).
    pub windows: u64,
    /// Alarms and clears published.
    pub alarms: u64,
    /// Publications the server dropped as duplicates (a window published before a takeover).
    pub duplicates: u64,
    /// Windows recomputed after a takeover and not published again (already in the output).
    pub suppressed: u64,
    /// Leases taken.
    pub taken: u64,
}

/// Stops an instance: its machines' leases are released and it returns.
#[derive(Debug, Clone)]
pub struct Shutdown(Arc<watch::Sender<bool>>);

impl Shutdown {
    /// A shutdown switch and the receiver an instance watches.
    pub fn new() -> (Shutdown, watch::Receiver<bool>) {
        let (tx, rx) = watch::channel(false);
        (Shutdown(Arc::new(tx)), rx)
    }

    /// Ask the instance to stop.
    pub fn trigger(&self) {
        let _ = self.0.send(true);
    }
}

/// What the instance's tasks share.
pub(crate) struct Shared {
    pub js: jetstream::Context,
    pub names: Names,
    pub config: FleetConfig,
    pub baselines: RefCell<Baselines>,
    pub settings: InstanceSettings,
    pub log: Box<dyn Fn(String)>,
    pub leases: kv::Store,
    pub instances: kv::Store,
    pub checkpoints: kv::Store,
    pub samples: stream::Stream,
    pub windows: stream::Stream,
    pub stats: RefCell<Stats>,
    pub shutdown: watch::Receiver<bool>,
    held: RefCell<BTreeMap<String, Rc<Cell<bool>>>>,
    failed: RefCell<BTreeSet<String>>,
}

/// Run an instance on the current thread until `shutdown` (connects to `url`, creates the
/// fleet's streams and buckets when missing, simulates every detector's healthy baseline, then
/// takes machines). `log` gets one line per lease taken, lost or released and per machine error.
///
/// # Errors
/// [`FleetError`]: the server, a baseline that cannot be simulated.
pub fn run_instance(
    url: &str,
    names: Names,
    config: FleetConfig,
    settings: InstanceSettings,
    shutdown: watch::Receiver<bool>,
    log: Box<dyn Fn(String)>,
) -> Result<Stats, FleetError> {
    let baselines = Baselines::default();
    run_instance_with(url, names, config, baselines, settings, shutdown, log)
}

/// [`run_instance`] with baselines already simulated (several instances in one process).
///
/// # Errors
/// As [`run_instance`].
pub fn run_instance_with(
    url: &str,
    names: Names,
    config: FleetConfig,
    mut baselines: Baselines,
    settings: InstanceSettings,
    shutdown: watch::Receiver<bool>,
    log: Box<dyn Fn(String)>,
) -> Result<Stats, FleetError> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| FleetError::nats("runtime", e))?;
    // Tasks left when the instance returns early are dropped with the set, inside the runtime
    // (the client's subscribers unsubscribe on drop).
    let _inside = rt.enter();
    let local = tokio::task::LocalSet::new();
    local.block_on(&rt, async move {
        let started = Instant::now();
        baselines.prepare(&config)?;
        log(format!(
            "healthy baselines simulated in {:.1} s",
            started.elapsed().as_secs_f64()
        ));
        let js = connect(url, &format!("ambfdi monitor {}", settings.id)).await?;
        let samples = ensure_samples_stream(&js, &names).await?;
        let (windows, _) = ensure_output_streams(&js, &names).await?;
        let ttl = Some(settings.lease_ttl);
        let shared = Rc::new(Shared {
            leases: ensure_bucket(&js, &names.leases_bucket(), ttl).await?,
            instances: ensure_bucket(&js, &names.instances_bucket(), ttl).await?,
            checkpoints: ensure_bucket(&js, &names.checkpoints_bucket(), None).await?,
            js,
            names,
            config,
            baselines: RefCell::new(baselines),
            settings,
            log,
            samples,
            windows,
            stats: RefCell::new(Stats::default()),
            shutdown,
            held: RefCell::new(BTreeMap::new()),
            failed: RefCell::new(BTreeSet::new()),
        });
        run(shared).await
    })
}

async fn run(shared: Rc<Shared>) -> Result<Stats, FleetError> {
    let id = shared.settings.id.clone();
    let mut tasks = Vec::new();
    let mut cooldown: BTreeMap<String, Instant> = BTreeMap::new();
    let mut shutdown = shared.shutdown.clone();
    loop {
        if *shutdown.borrow() {
            break;
        }
        shared
            .instances
            .put(&id, bytes::Bytes::new())
            .await
            .map_err(|e| FleetError::nats("instances bucket", e))?;
        let machines = machines(&shared).await?;
        let live = count_keys(&shared.instances).await?.max(1);
        let share = machines.len().div_ceil(live);
        let now = Instant::now();
        cooldown.retain(|_, t| *t > now);
        let held: Vec<String> = shared.held.borrow().keys().cloned().collect();
        if held.len() > share {
            for m in held.iter().rev().take(held.len() - share) {
                if let Some(flag) = shared.held.borrow().get(m) {
                    flag.set(true);
                }
                cooldown.insert(m.clone(), now + 3 * shared.settings.poll);
            }
        } else {
            let mut n = held.len();
            for m in &machines {
                if n >= share {
                    break;
                }
                if held.contains(m) || cooldown.contains_key(m) {
                    continue;
                }
                if let Some(lease) = Lease::try_acquire(&shared.leases, m, &id).await? {
                    n += 1;
                    shared.stats.borrow_mut().taken += 1;
                    let flag = Rc::new(Cell::new(false));
                    shared.held.borrow_mut().insert(m.clone(), flag.clone());
                    tasks.push(tokio::task::spawn_local(holding(
                        shared.clone(),
                        lease,
                        flag,
                        m.clone(),
                    )));
                }
            }
        }
        tasks.retain(|t| !t.is_finished());
        let _ = tokio::time::timeout(shared.settings.poll, shutdown.changed()).await;
    }
    for t in tasks {
        let _ = t.await;
    }
    let _ = shared.instances.delete(&id).await;
    let stats = shared.stats.borrow().clone();
    Ok(stats)
}

/// One machine's task: hold it, then say how that ended.
async fn holding(shared: Rc<Shared>, lease: Lease, flag: Rc<Cell<bool>>, m: String) {
    let r = hold(shared.clone(), lease, flag).await;
    shared.held.borrow_mut().remove(&m);
    match r {
        Ok(Ended::Released) => (shared.log)(format!("{m}: released")),
        Ok(Ended::Lost) => (shared.log)(format!("{m}: lease lost (another instance has it)")),
        Err(e) => {
            (shared.log)(format!(
                "error: {e} (the machine is left to other instances)"
            ));
            shared.failed.borrow_mut().insert(m);
        }
    }
}

/// The machines to watch: the fleet file's, and with a default detector every machine that has
/// samples in the stream.
async fn machines(shared: &Shared) -> Result<Vec<String>, FleetError> {
    let mut v: BTreeSet<String> = shared.config.machines.keys().cloned().collect();
    if shared.config.watches_any() {
        let mut subjects = shared
            .samples
            .info_with_subjects(shared.names.all("samples"))
            .await
            .map_err(|e| FleetError::nats("samples stream subjects", e))?;
        while let Some(s) = subjects.next().await {
            let (subject, _) = s.map_err(|e| FleetError::nats("samples stream subjects", e))?;
            if let Some(m) = shared.names.machine_of(&subject) {
                v.insert(m.to_string());
            }
        }
    }
    let failed = shared.failed.borrow();
    Ok(v.into_iter().filter(|m| !failed.contains(m)).collect())
}

async fn count_keys(store: &kv::Store) -> Result<usize, FleetError> {
    let mut keys = store
        .keys()
        .await
        .map_err(|e| FleetError::nats("instances bucket", e))?;
    let mut n = 0;
    while let Some(k) = keys.next().await {
        k.map_err(|e| FleetError::nats("instances bucket", e))?;
        n += 1;
    }
    Ok(n)
}
