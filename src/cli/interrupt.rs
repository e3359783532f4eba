//! SIGINT and SIGTERM during a render: the first asks the render to stop after the submissions
//! in flight, so their samples are saved; a second exits at once with the signal's status,
//! leaving every output as it was (outputs are written to a temporary file and renamed, so a
//! write cut short never replaces one).
//!
//! The handlers only set atomics (signal-hook's `flag` actions); the render loop polls them.

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::flag;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

/// The exit status of a process ended by `signal` as a shell reports it: 128 + its number.
pub fn exit_status(signal: usize) -> u8 {
    128u8.saturating_add(signal as u8)
}

/// The handlers, installed for as long as this lives (until the process ends: signal-hook does
/// not restore the default action, and a second signal must still exit at once).
pub struct Interrupt {
    requested: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

/// The handlers once installed: a sequence of renders in one process (`--frames`) shares them,
/// rather than stacking a set of handlers and a watcher thread per render.
static INSTALLED: std::sync::Mutex<Option<(Arc<AtomicBool>, Arc<AtomicUsize>)>> =
    std::sync::Mutex::new(None);

impl Interrupt {
    pub fn install() -> anyhow::Result<Interrupt> {
        let mut installed = INSTALLED.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((requested, signal)) = installed.as_ref() {
            return Ok(Interrupt {
                requested: requested.clone(),
                signal: signal.clone(),
            });
        }
        let requested = Arc::new(AtomicBool::new(false));
        let signal = Arc::new(AtomicUsize::new(0));
        for sig in [SIGINT, SIGTERM] {
            // In this order: a signal that finds `requested` already set exits; the first one
            // finds it clear, then sets it.
            flag::register_conditional_shutdown(
                sig,
                exit_status(sig as usize) as i32,
                requested.clone(),
            )?;
            flag::register_usize(sig, signal.clone(), sig as usize)?;
            flag::register(sig, requested.clone())?;
        }
        // Says at once that the signal was heard (the render loop only sees it between
        // submissions, and then waits for the ones in flight).
        let (watched, which) = (requested.clone(), signal.clone());
        std::thread::spawn(move || {
            while !watched.load(Ordering::SeqCst) {
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
            let name = signal_name(which.load(Ordering::SeqCst));
            println!(
                "vkrt: {name}: finishing the submissions in flight, then saving (a second signal exits at once without saving)"
            );
        });
        *installed = Some((requested.clone(), signal.clone()));
        Ok(Interrupt { requested, signal })
    }

    /// Set once a signal has asked the render to stop.
    pub fn flag(&self) -> &AtomicBool {
        &self.requested
    }

    /// The signal that asked, if one did: its name and the exit status that reports it.
    pub fn received(&self) -> Option<(&'static str, u8)> {
        if !self.requested.load(Ordering::SeqCst) {
            return None;
        }
        let sig = self.signal.load(Ordering::SeqCst);
        Some((signal_name(sig), exit_status(sig)))
    }
}

fn signal_name(sig: usize) -> &'static str {
    match sig as i32 {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}

/// A render stopped by a signal after saving what it had: `main` exits with `status`.
#[derive(Debug)]
pub struct Interrupted {
    pub status: u8,
    pub message: String,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}
impl std::error::Error for Interrupted {}
