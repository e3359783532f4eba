//! Bytes the CPU moved through mapped buffers since the process started: reads of readback
//! memory and writes of upload memory (uniform rings, staging, readbacks). The viewer logs the
//! per-frame difference, so "nothing is read back in the steady state" is a measurement.

use std::sync::atomic::{AtomicU64, Ordering};

static READ: AtomicU64 = AtomicU64::new(0);
static WRITTEN: AtomicU64 = AtomicU64::new(0);

pub(crate) fn note_read(bytes: u64) {
    READ.fetch_add(bytes, Ordering::Relaxed);
}

pub(crate) fn note_written(bytes: u64) {
    WRITTEN.fetch_add(bytes, Ordering::Relaxed);
}

/// (bytes read, bytes written) through mapped buffers so far.
pub fn host_bytes() -> (u64, u64) {
    (
        READ.load(Ordering::Relaxed),
        WRITTEN.load(Ordering::Relaxed),
    )
}
