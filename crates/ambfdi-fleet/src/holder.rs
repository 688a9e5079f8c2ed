//! The holder of one machine's lease: reads its blocks in order from its checkpoint, feeds its
//! monitor, publishes each window's results and checkpoints at every window boundary.

use std::cell::Cell;
use std::rc::Rc;
use std::time::{Duration, Instant};

use ambfdi::monitor::{MonitorEvent, MonitorState};
use async_nats::jetstream::consumer::{AckPolicy, DeliverPolicy, pull};
use futures_util::StreamExt;

use crate::FleetError;
use crate::block::SampleBlock;
use crate::instance::Shared;
use crate::lease::{Guarded, Lease};
use crate::machine::{Checkpoint, MachineMonitor};
use crate::server::{last_message, publish_once};

/// Blocks asked of the server at a time.
const BATCH_BLOCKS: usize = 32;
/// Bytes asked of the server at a time (a few blocks of 1000 rows of 36 channels).
const BATCH_BYTES: usize = 8 << 20;

/// How a holding ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// The lease was given up (asked to, or the instance stops).
    Released,
    /// The lease was lost (it expired and another instance took the machine).
    Lost,
}

/// Hold `lease` until released, lost or failed.
pub(crate) async fn hold(
    shared: Rc<Shared>,
    mut lease: Lease,
    release: Rc<Cell<bool>>,
) -> Result<Ended, FleetError> {
    let m = lease.machine().to_string();
    let names = &shared.names;
    let (value, mut ckpt) = Guarded::read(&shared.checkpoints, &m).await?;
    let checkpoint: Option<Checkpoint> = value
        .map(|v| serde_json::from_slice(&v))
        .transpose()
        .map_err(|e| FleetError::Machine {
            machine: m.clone(),
            message: format!("its checkpoint does not read: {e}"),
        })?;
    let setup = shared
        .config
        .setup(&m)
        .cloned()
        .ok_or_else(|| FleetError::Machine {
            machine: m.clone(),
            message: "not in the fleet file".into(),
        })?;
    let baseline = shared.baselines.borrow_mut().get(&setup)?;
    let cl = shared.baselines.borrow_mut().closed_loop(&setup)?;
    let state = checkpoint.as_ref().map(|c| c.state.clone());
    (shared.log)(format!(
        "{m}: taken, {}",
        match &state {
            Some(s) => format!(
                "resuming at window {} (sample {})",
                s.window, s.first_sample
            ),
            None => "from its first block".into(),
        }
    ));
    let mut monitor = MachineMonitor::new(&m, setup, baseline, shared.settings.monitor, state)
        .with_closed_loop(cl);
    // Windows already in the output (published by a holder that died before its checkpoint):
    // computed again, not published again.
    let published = match last_message(&shared.windows, &names.windows(&m)).await? {
        Some((p, _)) => serde_json::from_slice::<serde_json::Value>(&p)
            .ok()
            .and_then(|v| v.get("window").and_then(|w| w.as_u64())),
        None => None,
    };
    let deliver_policy = match &checkpoint {
        Some(c) => DeliverPolicy::ByStartSequence {
            start_sequence: c.seq,
        },
        None => DeliverPolicy::All,
    };
    // An ephemeral pull consumer without acknowledgements (the checkpoint is the position),
    // fetching a few blocks at a time: a backlog of blocks pushed at once would exceed the
    // server's pending limit for the connection (64 MB) and cut it as a slow consumer.
    let consumer = shared
        .samples
        .create_consumer(pull::Config {
            filter_subject: names.samples(&m),
            deliver_policy,
            ack_policy: AckPolicy::None,
            inactive_threshold: Duration::from_secs(60),
            ..Default::default()
        })
        .await
        .map_err(|e| FleetError::nats(format!("consumer of {m}"), e))?;
    let mut messages = consumer
        .stream()
        .max_messages_per_batch(BATCH_BLOCKS)
        .max_bytes_per_batch(BATCH_BYTES)
        .heartbeat(Duration::from_secs(5))
        .expires(Duration::from_secs(10))
        .messages()
        .await
        .map_err(|e| FleetError::nats(format!("messages of {m}"), e))?;
    let every = shared.settings.lease_ttl / 3;
    let mut renew_at = Instant::now() + every;
    loop {
        if release.get() || *shared.shutdown.borrow() {
            lease.release().await?;
            return Ok(Ended::Released);
        }
        let wait = renew_at
            .saturating_duration_since(Instant::now())
            .min(Duration::from_millis(200));
        let next = tokio::time::timeout(wait, messages.next()).await;
        if Instant::now() >= renew_at {
            if !lease.renew().await? {
                return Ok(Ended::Lost);
            }
            renew_at = Instant::now() + every;
        }
        let msg = match next {
            Err(_) => continue,
            Ok(None) => {
                return Err(FleetError::nats(
                    format!("messages of {m}"),
                    "the consumer ended",
                ));
            }
            Ok(Some(r)) => r.map_err(|e| FleetError::nats(format!("messages of {m}"), e))?,
        };
        let seq = msg
            .info()
            .map_err(|e| FleetError::nats(format!("message of {m}"), e))?
            .stream_sequence;
        let block = match SampleBlock::decode(&msg.payload) {
            Ok(b) => b,
            Err(source) => {
                // A block that does not decode is a break (the next one starts a new window).
                let e = FleetError::Block {
                    machine: m.clone(),
                    seq,
                    source,
                };
                (shared.log)(format!("{e}: skipped"));
                continue;
            }
        };
        // Let the instance's other machines (their lease renewals) run between blocks.
        tokio::task::yield_now().await;
        let mut from = 0;
        while from < block.rows() {
            let step = monitor.feed(&block, from)?;
            from = step.rows_done;
            let Some((events, state)) = step.boundary else {
                continue;
            };
            publish_events(&shared, &m, events, published).await?;
            let c = serde_json::to_vec(&Checkpoint { seq, state }).map_err(|e| {
                FleetError::Machine {
                    machine: m.clone(),
                    message: format!("checkpoint: {e}"),
                }
            })?;
            if !ckpt.write(c.into()).await? {
                return Ok(Ended::Lost);
            }
            if Instant::now() >= renew_at {
                if !lease.renew().await? {
                    return Ok(Ended::Lost);
                }
                renew_at = Instant::now() + every;
            }
        }
    }
}

/// Publish a boundary's events, alarms and clears before the window they follow (so a window in
/// the output means its alarm is there too), each with `Nats-Msg-Id` `<machine>.<window>`.
async fn publish_events(
    shared: &Shared,
    m: &str,
    events: Vec<MonitorEvent>,
    published: Option<u64>,
) -> Result<(), FleetError> {
    let mut ordered: Vec<MonitorEvent> = events
        .iter()
        .filter(|e| !matches!(e, MonitorEvent::Window(_)))
        .cloned()
        .collect();
    ordered.extend(
        events
            .into_iter()
            .filter(|e| matches!(e, MonitorEvent::Window(_))),
    );
    for e in ordered {
        let (window, subject) = match &e {
            MonitorEvent::Window(w) => (w.window, shared.names.windows(m)),
            MonitorEvent::Alarm(a) => (a.window, shared.names.alarms(m)),
            MonitorEvent::Clear(c) => (c.window, shared.names.alarms(m)),
        };
        if published.is_some_and(|p| window <= p) {
            shared.stats.borrow_mut().suppressed += 1;
            continue;
        }
        let mut v = serde_json::to_value(&e).map_err(|x| FleetError::Machine {
            machine: m.to_string(),
            message: format!("window {window}: {x}"),
        })?;
        if let Some(o) = v.as_object_mut() {
            o.insert("machine".into(), m.into());
        }
        let bytes = serde_json::to_vec(&v).unwrap_or_default();
        let dup =
            publish_once(&shared.js, &subject, &format!("{m}.{window}"), bytes.into()).await?;
        let mut s = shared.stats.borrow_mut();
        match e {
            MonitorEvent::Window(_) => s.windows += 1,
            _ => s.alarms += 1,
        }
        s.duplicates += u64::from(dup);
    }
    Ok(())
}

/// The state a machine's checkpoint holds, if any (for tools and tests).
///
/// # Errors
/// [`FleetError::Nats`], or a checkpoint that does not read.
pub async fn read_checkpoint(
    store: &async_nats::jetstream::kv::Store,
    machine: &str,
) -> Result<Option<(u64, MonitorState)>, FleetError> {
    let (v, _) = Guarded::read(store, machine).await?;
    v.map(|v| {
        serde_json::from_slice::<Checkpoint>(&v)
            .map(|c| (c.seq, c.state))
            .map_err(|e| FleetError::Machine {
                machine: machine.to_string(),
                message: format!("its checkpoint does not read: {e}"),
            })
    })
    .transpose()
}
