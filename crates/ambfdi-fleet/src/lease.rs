//! Leases: one key per machine in the `P_LEASES` bucket, written only with the revision the
//! writer last saw (compare-and-set), expiring with the bucket's age limit unless the holder
//! renews it.

use async_nats::jetstream::kv;

use crate::FleetError;

/// A machine's lease, held by this instance until it expires, is lost or released.
#[derive(Debug)]
pub struct Lease {
    store: kv::Store,
    machine: String,
    holder: String,
    revision: u64,
}

/// Whether an update failed because another writer came first (not a server failure).
fn lost_race(e: &kv::UpdateError) -> bool {
    e.kind() == kv::UpdateErrorKind::WrongLastRevision
}

impl Lease {
    /// Take the lease of `machine` for `holder` if nobody holds it (the key is absent, deleted or
    /// expired); `None` when another instance holds it or took it first.
    ///
    /// # Errors
    /// [`FleetError::Nats`].
    pub async fn try_acquire(
        store: &kv::Store,
        machine: &str,
        holder: &str,
    ) -> Result<Option<Lease>, FleetError> {
        let what = || format!("lease of {machine}");
        let entry = store
            .entry(machine)
            .await
            .map_err(|e| FleetError::nats(what(), e))?;
        let expect = match entry {
            None => 0,
            Some(e) if e.operation != kv::Operation::Put => e.revision,
            Some(_) => return Ok(None),
        };
        match store
            .update(machine, holder.to_string().into(), expect)
            .await
        {
            Ok(revision) => Ok(Some(Lease {
                store: store.clone(),
                machine: machine.to_string(),
                holder: holder.to_string(),
                revision,
            })),
            Err(e) if lost_race(&e) => Ok(None),
            Err(e) => Err(FleetError::nats(what(), e)),
        }
    }

    /// The machine.
    pub fn machine(&self) -> &str {
        &self.machine
    }

    /// Renew the lease; `false` when it was lost (it expired and another instance took it).
    ///
    /// # Errors
    /// [`FleetError::Nats`].
    pub async fn renew(&mut self) -> Result<bool, FleetError> {
        match self
            .store
            .update(&self.machine, self.holder.clone().into(), self.revision)
            .await
        {
            Ok(r) => {
                self.revision = r;
                Ok(true)
            }
            Err(e) if lost_race(&e) => Ok(false),
            Err(e) => Err(FleetError::nats(format!("lease of {}", self.machine), e)),
        }
    }

    /// Give the lease up (only if still this instance's: a delete with its revision).
    ///
    /// # Errors
    /// [`FleetError::Nats`].
    pub async fn release(self) -> Result<(), FleetError> {
        self.store
            .delete_expect_revision(&self.machine, Some(self.revision))
            .await
            .or_else(|e| {
                if e.kind() == kv::DeleteErrorKind::WrongLastRevision {
                    Ok(())
                } else {
                    Err(FleetError::nats(format!("release of {}", self.machine), e))
                }
            })
    }
}

/// A value kept in a bucket by compare-and-set (a machine's checkpoint): written only over the
/// revision its writer read, so that an instance that lost the machine cannot overwrite the
/// newer holder's.
#[derive(Debug)]
pub struct Guarded {
    store: kv::Store,
    key: String,
    revision: u64,
}

impl Guarded {
    /// Read `key`: its value (if any) and a handle to write it.
    ///
    /// # Errors
    /// [`FleetError::Nats`].
    pub async fn read(
        store: &kv::Store,
        key: &str,
    ) -> Result<(Option<bytes::Bytes>, Guarded), FleetError> {
        let entry = store
            .entry(key)
            .await
            .map_err(|e| FleetError::nats(format!("checkpoint of {key}"), e))?;
        let (value, revision) = match entry {
            None => (None, 0),
            Some(e) if e.operation != kv::Operation::Put => (None, e.revision),
            Some(e) => (Some(e.value), e.revision),
        };
        Ok((
            value,
            Guarded {
                store: store.clone(),
                key: key.to_string(),
                revision,
            },
        ))
    }

    /// Write `value`; `false` when another writer wrote since (this instance lost the machine).
    ///
    /// # Errors
    /// [`FleetError::Nats`].
    pub async fn write(&mut self, value: bytes::Bytes) -> Result<bool, FleetError> {
        match self.store.update(&self.key, value, self.revision).await {
            Ok(r) => {
                self.revision = r;
                Ok(true)
            }
            Err(e) if lost_race(&e) => Ok(false),
            Err(e) => Err(FleetError::nats(format!("checkpoint of {}", self.key), e)),
        }
    }
}
