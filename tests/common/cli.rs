//! Running the `vkrt` binary from a test: validation on whenever the layer is installed (any
//! message then fails the command), and a fresh temporary directory per test. Also the reading
//! of vkrt's Markdown tables, whose numbers are checked against each other within the precision
//! they are printed with.

use std::path::PathBuf;
use std::process::{Command, Output};

/// The `vkrt` command with `args`, validation on whenever the layer is installed.
pub fn command(args: &[&str]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vkrt"));
    cmd.args(args);
    if vkrt::gpu::context::validation_layer_available() {
        cmd.env("VKRT_VALIDATION", "1");
    }
    cmd
}

pub fn vkrt(args: &[&str]) -> Output {
    command(args).output().expect("run vkrt")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// An empty directory named for the calling test file, `name` and this process: the suite's
/// files share one binary, so the file's name keeps their directories apart.
#[track_caller]
pub fn temp_dir(name: &str) -> PathBuf {
    let file = std::path::Path::new(std::panic::Location::caller().file())
        .file_stem()
        .map_or_else(|| "tests".into(), |s| s.to_string_lossy().into_owned());
    let dir = std::env::temp_dir().join(format!("vkrt-{file}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A Markdown table's rows whose first cell is `first`, as cells.
pub fn table_rows<'t>(text: &'t str, first: &str) -> Vec<Vec<&'t str>> {
    text.lines()
        .filter(|l| l.starts_with(&format!("| {first} |")))
        .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
        .collect()
}

/// The values a printed number can stand for: `0.120` is anything in [0.1195, 0.1205]. Sums,
/// products and quotients of such intervals bound what the exact values give, so two printed
/// numbers are consistent exactly when their intervals overlap, however coarse the printing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iv {
    pub lo: f64,
    pub hi: f64,
}

impl Iv {
    pub fn exact(v: f64) -> Iv {
        Iv { lo: v, hi: v }
    }

    /// A number as printed, or an error naming it; finite and not negative.
    pub fn printed(text: &str) -> Result<Iv, String> {
        let v: f64 = text
            .parse()
            .map_err(|_| format!("{text:?} is not a number"))?;
        if !v.is_finite() || v < 0.0 {
            return Err(format!("{text:?} is not a finite non-negative number"));
        }
        let decimals = text.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
        let half = 0.5 * 10f64.powi(-decimals);
        Ok(Iv {
            lo: (v - half).max(0.0),
            hi: v + half,
        })
    }

    pub fn mid(self) -> f64 {
        0.5 * (self.lo + self.hi)
    }

    pub fn mul(self, o: Iv) -> Iv {
        Iv {
            lo: self.lo * o.lo,
            hi: self.hi * o.hi,
        }
    }

    /// Both intervals are of non-negative numbers; a divisor that may be 0 gives an unbounded top.
    pub fn div(self, o: Iv) -> Iv {
        Iv {
            lo: if o.hi > 0.0 { self.lo / o.hi } else { 0.0 },
            hi: if o.lo > 0.0 {
                self.hi / o.lo
            } else {
                f64::INFINITY
            },
        }
    }

    pub fn overlaps(self, o: Iv) -> bool {
        self.lo <= o.hi && o.lo <= self.hi
    }

    /// The values both allow, or an error saying what disagrees.
    pub fn meet(self, o: Iv, what: &str) -> Result<Iv, String> {
        if self.overlaps(o) {
            Ok(Iv {
                lo: self.lo.max(o.lo),
                hi: self.hi.min(o.hi),
            })
        } else {
            Err(format!(
                "{what}: [{:.6}, {:.6}] and [{:.6}, {:.6}] disagree",
                self.lo, self.hi, o.lo, o.hi
            ))
        }
    }
}
