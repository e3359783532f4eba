//! The one rule for every test that compares against checked-in files it can also rewrite
//! (shader-reflect's UPDATE_GOLDEN, the renderer's VKRT_WRITE_REFERENCE): rewriting happens only
//! when the variable is exactly `1`, and a rewriting run writes its files and then fails, so a CI
//! that inherits the variable can never pass while rewriting what it should be checking. Any
//! other value is refused rather than guessed at ("0" and "true" mean opposite things to
//! different people). Goldens that depend on the machine (the renderer's reference images) are
//! not rewritten in place: the run writes candidates elsewhere for a person to review and copy
//! (`candidates_written`). std only: tools/shader-reflect's tests include it too.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Compare with the checked-in file.
    Check,
    /// Write the file, then fail.
    Rewrite,
}

/// The mode a variable's value asks for: unset checks, exactly "1" rewrites, anything else
/// (empty included) is an error naming the value.
pub fn golden_mode(value: Option<&OsStr>) -> Result<Mode, String> {
    match value {
        None => Ok(Mode::Check),
        Some(v) if v == "1" => Ok(Mode::Rewrite),
        Some(v) => Err(format!(
            "{v:?} is not a valid value: set it to exactly 1 to rewrite the files, or unset it to check them"
        )),
    }
}

/// The mode `var` asks for in this process's environment; a bad value fails the test.
#[track_caller]
pub fn mode(var: &str) -> Mode {
    golden_mode(std::env::var_os(var).as_deref()).unwrap_or_else(|e| panic!("{var}: {e}"))
}

/// Ends a rewriting test: the file was written (or was already what it would be written as),
/// and the run fails all the same. `note` tells the reader whether to look at the diff.
#[track_caller]
pub fn rewritten(var: &str, file: &Path, note: &str) -> ! {
    panic!(
        "golden rewritten; rerun without {var}: {} ({note})",
        file.display()
    )
}

/// Ends a rewriting test that wrote a candidate beside, not over, the checked-in file: the run
/// fails all the same, and `review` says how the candidate compares with what is checked in.
#[track_caller]
pub fn candidates_written(var: &str, candidate: &Path, review: &str) -> ! {
    let dir = candidate.parent().unwrap_or(candidate);
    panic!(
        "candidate written, nothing under tests/data changed; rerun without {var}: {} ({review}). \
         Copy what passes review from {} into tests/data/ and commit it on its own",
        candidate.display(),
        dir.display()
    )
}

#[cfg(test)]
mod golden_mode_tests {
    use super::{golden_mode, Mode};
    use std::ffi::OsStr;

    #[test]
    fn unset_checks() {
        assert_eq!(golden_mode(None), Ok(Mode::Check));
    }

    #[test]
    fn exactly_one_rewrites() {
        assert_eq!(golden_mode(Some(OsStr::new("1"))), Ok(Mode::Rewrite));
    }

    #[test]
    fn every_other_value_is_an_error() {
        for v in ["0", "true", "", " 1", "1 ", "01", "yes"] {
            let e = golden_mode(Some(OsStr::new(v))).expect_err(v);
            assert!(e.contains(&format!("{v:?}")), "{v:?}: {e}");
        }
    }
}
