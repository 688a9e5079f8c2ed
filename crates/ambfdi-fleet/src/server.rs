//! The fleet's streams and buckets on the server, and the few JetStream operations it uses.

use std::time::Duration;

use async_nats::jetstream::{self, kv, stream};
use bytes::Bytes;

use crate::FleetError;
use crate::block::SampleBlock;
use crate::names::Names;

/// How long the output streams remember a `Nats-Msg-Id` (a window re-published after a
/// takeover within this time is dropped by the server).
pub const OUTPUT_DUPLICATE_WINDOW: Duration = Duration::from_secs(3600);
/// How long the samples stream remembers a block's `Nats-Msg-Id`.
pub const SAMPLES_DUPLICATE_WINDOW: Duration = Duration::from_secs(600);

/// Connect to the server at `url` (as `name`, for its monitoring).
///
/// # Errors
/// [`FleetError::Nats`].
pub async fn connect(url: &str, name: &str) -> Result<jetstream::Context, FleetError> {
    let client = async_nats::ConnectOptions::new()
        .name(name)
        .connect(url)
        .await
        .map_err(|e| FleetError::nats(format!("connect to {url}"), e))?;
    Ok(jetstream::new(client))
}

async fn ensure_stream(
    js: &jetstream::Context,
    name: String,
    subject: String,
    duplicate_window: Duration,
) -> Result<stream::Stream, FleetError> {
    js.get_or_create_stream(stream::Config {
        name: name.clone(),
        subjects: vec![subject],
        duplicate_window,
        storage: stream::StorageType::File,
        ..Default::default()
    })
    .await
    .map_err(|e| FleetError::nats(format!("stream {name}"), e))
}

/// The samples stream `P_SAMPLES` (`P.*.samples`), created if missing.
///
/// # Errors
/// [`FleetError::Nats`].
pub async fn ensure_samples_stream(
    js: &jetstream::Context,
    names: &Names,
) -> Result<stream::Stream, FleetError> {
    ensure_stream(
        js,
        names.samples_stream(),
        names.all("samples"),
        SAMPLES_DUPLICATE_WINDOW,
    )
    .await
}

/// The output streams `P_WINDOWS` and `P_ALARMS`, created if missing.
///
/// # Errors
/// [`FleetError::Nats`].
pub async fn ensure_output_streams(
    js: &jetstream::Context,
    names: &Names,
) -> Result<(stream::Stream, stream::Stream), FleetError> {
    let w = ensure_stream(
        js,
        names.windows_stream(),
        names.all("windows"),
        OUTPUT_DUPLICATE_WINDOW,
    )
    .await?;
    let a = ensure_stream(
        js,
        names.alarms_stream(),
        names.all("alarms"),
        OUTPUT_DUPLICATE_WINDOW,
    )
    .await?;
    Ok((w, a))
}

/// The bucket `name`, created with entries that expire after `ttl` (none: kept) if missing.
/// The bucket's stream is created here with the KV conventions (`KV_<name>`, subjects
/// `$KV.<name>.>`, one value per key, rollups, direct gets), not by the client's
/// `create_key_value`, which needs an account-info reply the Debian server (2.9) does not give
/// in the form the client parses.
///
/// # Errors
/// [`FleetError::Nats`].
pub async fn ensure_bucket(
    js: &jetstream::Context,
    name: &str,
    ttl: Option<Duration>,
) -> Result<kv::Store, FleetError> {
    if let Ok(s) = js.get_key_value(name).await {
        return Ok(s);
    }
    let max_age = ttl.unwrap_or_default();
    let duplicate_window = match ttl {
        Some(t) => t.min(Duration::from_secs(120)),
        None => Duration::from_secs(120),
    };
    js.get_or_create_stream(stream::Config {
        name: format!("KV_{name}"),
        subjects: vec![format!("$KV.{name}.>")],
        max_messages_per_subject: 1,
        max_age,
        duplicate_window,
        storage: stream::StorageType::File,
        allow_rollup: true,
        deny_delete: true,
        allow_direct: true,
        discard: stream::DiscardPolicy::New,
        num_replicas: 1,
        ..Default::default()
    })
    .await
    .map_err(|e| FleetError::nats(format!("bucket {name}"), e))?;
    js.get_key_value(name)
        .await
        .map_err(|e| FleetError::nats(format!("bucket {name}"), e))
}

/// Publish `payload` on `subject` with `Nats-Msg-Id` `id` and wait for the server's
/// acknowledgement; whether the server already had that id (a duplicate it did not store).
///
/// # Errors
/// [`FleetError::Nats`].
pub async fn publish_once(
    js: &jetstream::Context,
    subject: &str,
    id: &str,
    payload: Bytes,
) -> Result<bool, FleetError> {
    let mut headers = async_nats::HeaderMap::new();
    headers.insert(async_nats::header::NATS_MESSAGE_ID, id);
    let ack = js
        .publish_with_headers(subject.to_string(), headers, payload)
        .await
        .map_err(|e| FleetError::nats(format!("publish {subject} ({id})"), e))?
        .await
        .map_err(|e| FleetError::nats(format!("publish {subject} ({id})"), e))?;
    Ok(ack.duplicate)
}

/// The last message on `subject` in `stream`, if any: its payload and sequence.
///
/// # Errors
/// [`FleetError::Nats`].
pub async fn last_message(
    stream: &stream::Stream,
    subject: &str,
) -> Result<Option<(Bytes, u64)>, FleetError> {
    match stream.get_last_raw_message_by_subject(subject).await {
        Ok(m) => Ok(Some((m.payload, m.sequence))),
        Err(e) if e.kind() == stream::LastRawMessageErrorKind::NoMessageFound => Ok(None),
        Err(e) => Err(FleetError::nats(format!("last message of {subject}"), e)),
    }
}

/// The last block on a machine's samples subject, if any.
///
/// # Errors
/// [`FleetError::Nats`]; [`FleetError::Block`] when it does not decode.
pub async fn last_block(
    stream: &stream::Stream,
    subject: &str,
) -> Result<Option<SampleBlock>, FleetError> {
    let Some((payload, seq)) = last_message(stream, subject).await? else {
        return Ok(None);
    };
    SampleBlock::decode(&payload)
        .map(Some)
        .map_err(|source| FleetError::Block {
            machine: subject.to_string(),
            seq,
            source,
        })
}

/// Every message of stream `name` on subjects `filter` (`P.*.windows`), in order: subject and
/// payload (for tools and tests that read a fleet's outputs).
///
/// # Errors
/// [`FleetError::Nats`].
pub async fn read_all(
    js: &jetstream::Context,
    name: &str,
    filter: &str,
) -> Result<Vec<(String, Bytes)>, FleetError> {
    use async_nats::jetstream::consumer::{DeliverPolicy, pull::OrderedConfig};
    use futures_util::StreamExt;
    let what = || format!("read {name}");
    let mut stream = js
        .get_stream(name)
        .await
        .map_err(|e| FleetError::nats(what(), e))?;
    if stream
        .info()
        .await
        .map_err(|e| FleetError::nats(what(), e))?
        .state
        .messages
        == 0
    {
        return Ok(Vec::new());
    }
    let consumer = stream
        .create_consumer(OrderedConfig {
            filter_subject: filter.to_string(),
            deliver_policy: DeliverPolicy::All,
            ..Default::default()
        })
        .await
        .map_err(|e| FleetError::nats(what(), e))?;
    let mut messages = consumer
        .messages()
        .await
        .map_err(|e| FleetError::nats(what(), e))?;
    let mut out = Vec::new();
    while let Ok(Some(m)) = tokio::time::timeout(Duration::from_secs(2), messages.next()).await {
        let m = m.map_err(|e| FleetError::nats(what(), e))?;
        let pending = m.info().map(|i| i.pending).unwrap_or(0);
        out.push((m.subject.to_string(), m.payload.clone()));
        if pending == 0 {
            break;
        }
    }
    Ok(out)
}
