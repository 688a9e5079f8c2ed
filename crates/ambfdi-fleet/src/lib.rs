//! A fleet of [`ambfdi`] monitors on NATS JetStream (method.md section 14.1): machines publish
//! their samples as compact binary blocks, N interchangeable instances share the machines by
//! leases, and every window's result and every alarm is published exactly once.
//!
//! # Subjects
//!
//! With prefix `P` (see [`names::Names`]): samples of machine `M` on `P.M.samples` (stream
//! `P_SAMPLES`), per-window results on `P.M.windows` (`P_WINDOWS`), alarms and clears on
//! `P.M.alarms` (`P_ALARMS`); leases in the KV bucket `P_LEASES`, live instances in
//! `P_INSTANCES`, checkpoints in `P_CHECKPOINTS`.
//!
//! # The sample block (version 1)
//!
//! One message on `P.M.samples` is one [`block::SampleBlock`]: consecutive samples of one
//! machine at a fixed rate. Every number is little-endian; the header does not depend on the
//! machine.
//!
//! | offset | bytes | field |
//! |---|---|---|
//! | 0 | 4 | magic `AMBS` |
//! | 4 | 2 | version, `u16` = 1 |
//! | 6 | 2 | flags, `u16`: bit 0 = the block carries column labels; other bits 0 |
//! | 8 | 8 | first sample, `u64`: index of the block's first row in the machine's stream |
//! | 16 | 4 | rows, `u32` |
//! | 20 | 4 | columns, `u32` (1 to 4096) |
//! | 24 | 8 | rate, `f64` (Hz, > 0) |
//! | 32 | 8 | t0, `f64` (s): time of sample 0 (row `r` is at `t0 + (first + r) / rate`) |
//! | 40 | | labels when flag 0 is set: per column a `u16` length (1 to 255) and UTF-8 bytes |
//! | | 8 x rows x columns | values, `f64`, row after row (all columns of a row together), finite |
//! | end - 4 | 4 | CRC-32 (IEEE, as zlib's) of every byte before it |
//!
//! Without labels, the columns are those of the machine's channel map in the fleet file (its
//! `[[channel]]` columns, in order). Labels are the record's column names: native labels
//! (`z1`, `i_z1`, as `ambfdi simulate` writes them) or, with a map, the file's own names. A
//! block is at most 1 MiB (the server's default payload limit); [`block::SampleBlock::decode`]
//! rejects a block that is truncated, has trailing bytes, another magic or version, unknown
//! flags, a checksum that does not match, or a value that is not finite.
//!
//! # Exactly once
//!
//! A machine is processed by the holder of its lease ([`lease::Lease`], a KV key written by
//! compare-and-set, expiring unless renewed). At every window boundary the holder publishes the
//! window's alarm or clear, then its result, each with `Nats-Msg-Id = <machine>.<window>`, waits
//! for the server's acknowledgements, and then checkpoints the monitor's state and the stream
//! sequence to resume from ([`machine::Checkpoint`], also by compare-and-set). An instance that
//! dies loses its leases after their time to live; the next holder restores the checkpoint and
//! reads on from there. Windows it computes again (the dead holder published them but did not
//! checkpoint) carry the same ids: the output streams drop them (duplicate window
//! [`server::OUTPUT_DUPLICATE_WINDOW`]), and the holder does not even publish windows up to
//! the last one already on the machine's windows subject.

pub mod block;
pub mod config;
mod error;
pub mod holder;
pub mod instance;
pub mod lease;
pub mod machine;
pub mod names;
pub mod publish;
pub mod server;

pub use error::FleetError;
pub use tokio::runtime::Runtime;

/// A single-threaded runtime for the publisher (an instance makes its own).
///
/// # Errors
/// The OS error when the runtime cannot start.
pub fn runtime() -> std::io::Result<Runtime> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
}
