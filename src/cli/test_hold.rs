//! A test hook of `vkrt render` (tests/long_render.rs), apart from the render job it holds. It
//! reads its variable only in a build with the `test-support` feature (the tests' build); a
//! release binary never holds.

use std::time::{Duration, Instant};

/// Tests only (`VKRT_TEST_HOLD=samples[,save]`, like `VKRT_INJECT_DEVICE_LOST`): places where
/// the render waits for a signal, so tests/long_render.rs signals a render that is known to be
/// partway (`samples`: after the first submission with samples, until the first signal) and to
/// be still saving (`save`: after a signal stopped it, before anything is read or written, until
/// a second signal ends the process). Each says so on stdout; the wait is bounded so a test
/// that sends nothing fails rather than hangs.
#[derive(Clone, Copy, Default)]
pub(super) struct TestHold {
    pub(super) samples: bool,
    pub(super) save: bool,
}

impl TestHold {
    const LIMIT: Duration = Duration::from_secs(60);

    #[cfg(not(feature = "test-support"))]
    pub(super) fn from_env() -> TestHold {
        TestHold::default()
    }

    #[cfg(feature = "test-support")]
    pub(super) fn from_env() -> TestHold {
        let value = std::env::var("VKRT_TEST_HOLD").unwrap_or_default();
        let has = |w: &str| value.split(',').any(|v| v.trim() == w);
        TestHold {
            samples: has("samples"),
            save: has("save"),
        }
    }

    pub(super) fn wait(until: impl Fn() -> bool) {
        let start = Instant::now();
        while !until() && start.elapsed() < Self::LIMIT {
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}
