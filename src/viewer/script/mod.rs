//! The viewer's input script: timed input events (camera moves, clicks on named settings) that let
//! tests drive the UI of `vkrt view SCENE --frames N --screenshot OUT.png --script FILE`.
//!
//! # Format
//!
//! UTF-8 text, one event per line. `#` starts a comment that runs to the end of the line, wherever
//! it stands (so a path or a log text cannot contain `#`); blank lines are ignored. A line is a
//! time, then an action and its arguments, separated by whitespace:
//!
//! ```text
//! # Compare the filtered and the raw AO after a quarter turn.
//! 0      view ao
//! 0      set ao.filter full
//! 10     orbit 200 0            # a 200-pixel left drag to the right
//! 0.5s   click ao.half_res
//! 1 s    screenshot out/half res.png
//! 61     view ao-raw
//! 62     screenshot out/raw.png
//! 62     quit
//! ```
//!
//! ## Times
//!
//! - `N`: a frame number, from 0. The event happens before frame N is rendered, so `0` applies
//!   to the first frame.
//! - `Ts` or `T s` (`0.5s`, `2 s`): seconds since the first frame. The event happens before the
//!   first frame whose time is at or after T: frame ceil(T / frame_dt), where frame_dt is the
//!   frame time given to [`Script::scheduler`]. Headless runs advance a fixed
//!   [`HEADLESS_FRAME_DT`] (1/60 s) per frame, so there `0.5s` is frame 30 on every machine.
//!
//! Frame times must not decrease from one frame-time line to the next, nor seconds from one
//! seconds line to the next. A frame time and a seconds time may come in either order, because
//! which is earlier depends on the frame rate. Events due before the same frame happen in file
//! order.
//!
//! ## Actions
//!
//! | Line (after the time) | Effect |
//! |---|---|
//! | `orbit DX DY` | orbit the camera as a left drag of DX, DY pixels would |
//! | `pan DX DY` | pan as a pan drag of DX, DY pixels would |
//! | `dolly STEPS` | dolly as STEPS mouse-wheel steps would (fractional or negative allowed) |
//! | `look DX DY` | turn the fly-mode camera as a mouse move of DX, DY pixels would |
//! | `key down NAME`, `key up NAME` | hold or release a key: `w a s d q e` (fly-mode movement), `shift`, `f` (frame the scene), `r` (reset the camera) |
//! | `press NAME` | the key down then up before the same frame: a tap, which triggers `f` and `r` but holds a movement key for no frame |
//! | `view NAME` | show `pt`, `ao`, `normal`, `depth`, `velocity`, `albedo`, `ao-raw`, `ao-temporal` or `ao-spatial` |
//! | `click NAME` | toggle the named checkbox setting (`ao.half_res`, `ao.interleave`) |
//! | `set NAME VALUE` | set a named setting (`pt.target_spp 64`, `ao.radius inf`, `ao.filter full`) |
//! | `resize W H` | resize the window to W x H pixels (positive whole numbers) |
//! | `open PATH` | open another scene; PATH is the rest of the line, spaces included |
//! | `screenshot PATH` | save the displayed image; PATH is the rest of the line |
//! | `log TEXT` | echo TEXT (the rest of the line) to the log |
//! | `quit` | stop the viewer |
//!
//! Setting names are dotted lowercase identifiers (`[a-z][a-z0-9_]*`, joined by `.`). This module
//! checks only that syntax: the viewer rejects names it does not know, and values of the wrong
//! kind. A VALUE is `true` or `false`, a number (`64`, `-0.25`, `1e3`, `inf`, `-inf`), or a word
//! that starts with a letter (`full`); all are case-sensitive. Paths are taken literally: no
//! quoting, no escapes, surrounding whitespace dropped.
//!
//! ## Errors
//!
//! A line that does not parse fails the whole script with `FILE:LINE: "TEXT": what is wrong`, for
//! example `demo.txt:7: "3 orbit 3": orbit needs DX and DY`. A wrong script is a broken test, so
//! nothing is skipped or guessed.
//!
//! ## Code
//!
//! `event` holds what a line means, `parse` turns a line's text into it, and `schedule` hands the
//! events out frame by frame; this file holds the script itself and its errors.

mod event;
mod parse;
mod schedule;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

pub use event::{Action, Event, Key, Time, Value, View};
pub use schedule::Scheduler;

use parse::{parse_action, parse_time};

/// The frame time of headless runs, fixed so that seconds in a script name the same frames on
/// every machine.
pub const HEADLESS_FRAME_DT: f64 = 1.0 / 60.0;

#[derive(Debug, thiserror::Error)]
pub enum ScriptError {
    #[error("{}: cannot read the script", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// `text` is the line without its comment and surrounding whitespace; `line` counts from 1.
    #[error("{file}:{line}: \"{text}\": {what}")]
    Parse {
        file: String,
        line: usize,
        text: String,
        what: String,
    },
}

/// A parsed script: its events in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct Script {
    source_name: String,
    events: Vec<Event>,
}

impl Script {
    /// Parses `text`; `source_name` (usually the file's path) names the script in errors.
    pub fn parse(text: &str, source_name: &str) -> Result<Script, ScriptError> {
        // Editors on Windows may save UTF-8 with a byte-order mark, which would spoil line 1.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut events = Vec::new();
        let mut last_frame: Option<(u64, usize)> = None;
        let mut last_seconds: Option<(f64, usize)> = None;
        for (index, raw) in text.lines().enumerate() {
            let line = index + 1;
            let content = raw.split('#').next().unwrap_or("").trim();
            if content.is_empty() {
                continue;
            }
            let error = |what: String| ScriptError::Parse {
                file: source_name.to_owned(),
                line,
                text: content.to_owned(),
                what,
            };
            let (time, rest) = parse_time(content).map_err(error)?;
            match time {
                Time::Frame(n) => {
                    if let Some((previous, previous_line)) = last_frame {
                        if n < previous {
                            return Err(error(format!(
                                "time goes backwards: frame {n} after frame {previous} on line \
                                 {previous_line}"
                            )));
                        }
                    }
                    last_frame = Some((n, line));
                }
                Time::Seconds(t) => {
                    if let Some((previous, previous_line)) = last_seconds {
                        if t < previous {
                            return Err(error(format!(
                                "time goes backwards: {t}s after {previous}s on line \
                                 {previous_line}"
                            )));
                        }
                    }
                    last_seconds = Some((t, line));
                }
            }
            let action = parse_action(rest).map_err(error)?;
            events.push(Event { time, action, line });
        }
        Ok(Script {
            source_name: source_name.to_owned(),
            events,
        })
    }

    /// Reads and parses a script file; errors name the file as given.
    pub fn load(path: impl AsRef<Path>) -> Result<Script, ScriptError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScriptError::Io {
            path: path.to_owned(),
            source,
        })?;
        Script::parse(&text, &path.display().to_string())
    }

    pub fn source_name(&self) -> &str {
        &self.source_name
    }

    /// In file order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Hands out the events frame by frame, with seconds turned into frames `frame_dt` seconds
    /// apart ([`HEADLESS_FRAME_DT`] in headless runs).
    ///
    /// # Panics
    ///
    /// If `frame_dt` is not a positive finite number.
    pub fn scheduler(&self, frame_dt: f64) -> Scheduler {
        assert!(
            frame_dt.is_finite() && frame_dt > 0.0,
            "the frame time must be positive and finite, not {frame_dt}"
        );
        Scheduler::new(&self.events, frame_dt)
    }
}
