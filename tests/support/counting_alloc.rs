//! A global allocator that counts every Rust allocation (live bytes, their peak since the last
//! reset, the largest single request) and refuses requests over a cap, so that an allocation
//! made from a forged header's claimed size is a recorded refusal instead of the machine's
//! memory. Used by tests/bad_images.rs and tests/gltf_fuzz.rs, each installing it:
//!
//! ```ignore
//! #[path = "support/counting_alloc.rs"]
//! mod counting_alloc;
//! #[global_allocator]
//! static ALLOCATOR: counting_alloc::Counting = counting_alloc::Counting;
//! ```
#![allow(dead_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::OnceLock;

pub struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
static LARGEST: AtomicUsize = AtomicUsize::new(0);
/// A single request above this is refused; 0: no cap.
static MAX_SINGLE: AtomicUsize = AtomicUsize::new(0);
/// A request that would take the live bytes above this is refused; 0: no cap.
static MAX_LIVE: AtomicUsize = AtomicUsize::new(0);
static REFUSED: AtomicBool = AtomicBool::new(false);
/// Printed at a refusal: formatting there could allocate.
static MESSAGE: OnceLock<&'static [u8]> = OnceLock::new();

/// Caps (0: none) and the line printed when a request is refused.
pub fn set_caps(max_single: usize, max_live: usize, message: &'static [u8]) {
    MAX_SINGLE.store(max_single, Ordering::Relaxed);
    MAX_LIVE.store(max_live, Ordering::Relaxed);
    let _ = MESSAGE.set(message);
}

pub fn live() -> usize {
    LIVE.load(Ordering::Relaxed)
}

pub fn peak() -> usize {
    PEAK.load(Ordering::Relaxed)
}

pub fn largest() -> usize {
    LARGEST.load(Ordering::Relaxed)
}

pub fn refused() -> bool {
    REFUSED.load(Ordering::Relaxed)
}

/// Peak and largest request from now on.
pub fn reset() {
    PEAK.store(LIVE.load(Ordering::Relaxed), Ordering::Relaxed);
    LARGEST.store(0, Ordering::Relaxed);
}

/// `grow` more live bytes in a request of `size`.
fn admit(size: usize, grow: usize) -> bool {
    let single = MAX_SINGLE.load(Ordering::Relaxed);
    let live = MAX_LIVE.load(Ordering::Relaxed);
    let over_single = single != 0 && size > single;
    let over_live = live != 0 && LIVE.load(Ordering::Relaxed).saturating_add(grow) > live;
    if over_single || over_live {
        REFUSED.store(true, Ordering::Relaxed);
        let message = MESSAGE.get().copied().unwrap_or(b"allocation refused\n");
        let _ = std::io::stderr().write_all(message);
        return false;
    }
    true
}

fn added(size: usize) {
    let live = LIVE.fetch_add(size, Ordering::Relaxed) + size;
    PEAK.fetch_max(live, Ordering::Relaxed);
    LARGEST.fetch_max(size, Ordering::Relaxed);
}

// SAFETY: forwards to System; the counters are plain atomics.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if !admit(layout.size(), layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.alloc(layout);
        if !p.is_null() {
            added(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if !admit(layout.size(), layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.alloc_zeroed(layout);
        if !p.is_null() {
            added(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if !admit(new_size, new_size.saturating_sub(layout.size())) {
            return std::ptr::null_mut();
        }
        let p = System.realloc(ptr, layout, new_size);
        if !p.is_null() {
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
            added(new_size);
        }
        p
    }
}
