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

use std::path::{Path, PathBuf};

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

/// When an event happens: before a frame is rendered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Time {
    /// Before frame N (from 0) is rendered.
    Frame(u64),
    /// Before the first frame rendered at or after this many seconds since the first frame.
    Seconds(f64),
}

impl Time {
    /// The frame this time falls on when frames are `frame_dt` seconds apart.
    pub fn frame(self, frame_dt: f64) -> u64 {
        match self {
            Time::Frame(n) => n,
            Time::Seconds(t) => {
                // The quotient is rarely exact in binary (0.5 / (1/60) is 30.000000000000004), and
                // a plain ceil would push a time that lies on a frame to the next one.
                let frames = t / frame_dt;
                (frames - 1e-9 * frames.max(1.0)).ceil().max(0.0) as u64
            }
        }
    }
}

/// A key the script can hold, release or tap.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Key {
    W,
    A,
    S,
    D,
    Q,
    E,
    Shift,
    /// Frame the scene.
    F,
    /// Reset the camera.
    R,
}

impl Key {
    pub const ALL: [Key; 9] = [
        Key::W,
        Key::A,
        Key::S,
        Key::D,
        Key::Q,
        Key::E,
        Key::Shift,
        Key::F,
        Key::R,
    ];

    /// The name scripts use.
    pub fn name(self) -> &'static str {
        match self {
            Key::W => "w",
            Key::A => "a",
            Key::S => "s",
            Key::D => "d",
            Key::Q => "q",
            Key::E => "e",
            Key::Shift => "shift",
            Key::F => "f",
            Key::R => "r",
        }
    }

    pub fn from_name(name: &str) -> Option<Key> {
        Key::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// What the viewer displays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum View {
    PathTraced,
    /// The path tracer's SVGF state: the variance its filter starts from, the history length.
    SvgfVariance,
    SvgfHistory,
    Ao,
    Normal,
    Depth,
    Velocity,
    Albedo,
    AoRaw,
    AoTemporal,
    AoSpatial,
}

impl View {
    pub const ALL: [View; 11] = [
        View::PathTraced,
        View::SvgfVariance,
        View::SvgfHistory,
        View::Ao,
        View::Normal,
        View::Depth,
        View::Velocity,
        View::Albedo,
        View::AoRaw,
        View::AoTemporal,
        View::AoSpatial,
    ];

    /// The name scripts use.
    pub fn name(self) -> &'static str {
        match self {
            View::PathTraced => "pt",
            View::SvgfVariance => "pt-variance",
            View::SvgfHistory => "pt-history",
            View::Ao => "ao",
            View::Normal => "normal",
            View::Depth => "depth",
            View::Velocity => "velocity",
            View::Albedo => "albedo",
            View::AoRaw => "ao-raw",
            View::AoTemporal => "ao-temporal",
            View::AoSpatial => "ao-spatial",
        }
    }

    /// Whether the path tracer renders this view (else the AO technique does).
    pub fn path_traced(self) -> bool {
        matches!(
            self,
            View::PathTraced | View::SvgfVariance | View::SvgfHistory
        )
    }

    pub fn from_name(name: &str) -> Option<View> {
        View::ALL.into_iter().find(|v| v.name() == name)
    }
}

/// The value of a `set`; the viewer decides which kind each setting takes.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Bool(bool),
    /// Finite, or infinite from `inf` / `-inf`; never NaN.
    Number(f64),
    Word(String),
}

#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Pixels, as a left drag.
    Orbit {
        dx: f64,
        dy: f64,
    },
    /// Pixels, as a pan drag.
    Pan {
        dx: f64,
        dy: f64,
    },
    /// Mouse-wheel steps.
    Dolly {
        steps: f64,
    },
    /// Pixels, as a fly-mode mouse move.
    Look {
        dx: f64,
        dy: f64,
    },
    KeyDown(Key),
    KeyUp(Key),
    /// Down then up before the same frame.
    Press(Key),
    View(View),
    /// Toggle a checkbox setting; only the name's syntax is checked.
    Click(String),
    /// Only the name's syntax is checked.
    Set {
        name: String,
        value: Value,
    },
    Resize {
        width: u32,
        height: u32,
    },
    Open(PathBuf),
    Screenshot(PathBuf),
    Log(String),
    Quit,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub time: Time,
    pub action: Action,
    /// The line in the script, from 1, for the viewer's own errors (an unknown setting).
    pub line: usize,
}

/// A parsed script: its events in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct Script {
    source_name: String,
    events: Vec<Event>,
}

const ACTIONS: [&str; 14] = [
    "orbit",
    "pan",
    "dolly",
    "look",
    "key",
    "press",
    "view",
    "click",
    "set",
    "resize",
    "open",
    "screenshot",
    "log",
    "quit",
];

const TIME_SYNTAX: &str = "a line starts with a frame number (12) or seconds (0.5s)";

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
        let frames: Vec<u64> = self.events.iter().map(|e| e.time.frame(frame_dt)).collect();
        let mut order: Vec<usize> = (0..frames.len()).collect();
        order.sort_by_key(|&i| (frames[i], i));
        Scheduler {
            events: self.events.clone(),
            frames,
            order,
            next: 0,
        }
    }
}

/// Hands out a script's events as frames go by, each exactly once.
#[derive(Clone, Debug)]
pub struct Scheduler {
    events: Vec<Event>,
    /// The frame of each event, in file order.
    frames: Vec<u64>,
    /// Event indices by (frame, file order): mixed time kinds can put a later line on an earlier
    /// frame, and this keeps `due` from rescanning the whole script every frame.
    order: Vec<usize>,
    /// How many of `order` have been handed out.
    next: usize,
}

impl Scheduler {
    /// Every event not handed out yet that happens before `frame` is rendered, in file order.
    /// Skipped frames lose nothing: their events come with the next call.
    pub fn due(&mut self, frame: u64) -> Vec<Event> {
        let start = self.next;
        while self.next < self.order.len() && self.frames[self.order[self.next]] <= frame {
            self.next += 1;
        }
        let mut due = self.order[start..self.next].to_vec();
        due.sort_unstable();
        due.into_iter().map(|i| self.events[i].clone()).collect()
    }

    /// Whether every event has been handed out.
    pub fn finished(&self) -> bool {
        self.next == self.order.len()
    }

    /// The frame of the latest event, `None` for an empty script. Its event happens before that
    /// frame is rendered, so seeing its effect takes `last_frame + 1` frames.
    pub fn last_frame(&self) -> Option<u64> {
        // `order` is sorted by frame: the viewer asks every frame, and a soak's script is long.
        self.order.last().map(|&i| self.frames[i])
    }
}

/// The first whitespace-separated token and the rest, without its leading whitespace.
fn next_token(s: &str) -> (&str, &str) {
    match s.split_once(char::is_whitespace) {
        Some((token, rest)) => (token, rest.trim_start()),
        None => (s, ""),
    }
}

fn parse_time(content: &str) -> Result<(Time, &str), String> {
    let (token, rest) = next_token(content);
    if let Some(seconds) = token.strip_suffix('s') {
        return Ok((parse_seconds(seconds, token)?, rest));
    }
    let (unit, after_unit) = next_token(rest);
    if unit == "s" {
        return Ok((parse_seconds(token, token)?, after_unit));
    }
    if !token.is_empty() && token.bytes().all(|b| b.is_ascii_digit()) {
        return token
            .parse()
            .map(|n| (Time::Frame(n), rest))
            .map_err(|_| format!("frame {token} is too large"));
    }
    if ACTIONS.contains(&token) {
        return Err(format!("no time: {TIME_SYNTAX}"));
    }
    Err(match decimal(token) {
        Some(t) if t < 0.0 => format!("bad time \"{token}\": times start at 0"),
        Some(_) => format!(
            "bad time \"{token}\": a frame number is a whole number, seconds take an s \
             ({token}s)"
        ),
        None => format!("bad time \"{token}\": {TIME_SYNTAX}"),
    })
}

fn parse_seconds(number: &str, token: &str) -> Result<Time, String> {
    match decimal(number) {
        Some(t) if t >= 0.0 => Ok(Time::Seconds(t)),
        _ => Err(format!(
            "bad time \"{token}\": seconds are a number from 0, such as 0.5s"
        )),
    }
}

/// A finite number in decimal notation. `f64::from_str` alone would also take `inf`, `NaN` and
/// `infinity`, which mean nothing as a drag distance or a time.
fn decimal(token: &str) -> Option<f64> {
    let plain = token
        .bytes()
        .all(|b| b.is_ascii_digit() || b"+-.eE".contains(&b))
        && token.bytes().any(|b| b.is_ascii_digit());
    match token.parse::<f64>() {
        Ok(v) if plain && v.is_finite() => Some(v),
        _ => None,
    }
}

fn number(token: &str, what: &str) -> Result<f64, String> {
    decimal(token).ok_or_else(|| format!("{what} must be a number, not \"{token}\""))
}

/// Exactly N arguments; `usage` names them for the message.
fn args<'a, const N: usize>(
    action: &str,
    args: &'a str,
    usage: &str,
) -> Result<[&'a str; N], String> {
    let tokens: Vec<&str> = args.split_whitespace().collect();
    if tokens.len() < N {
        return Err(format!("{action} needs {usage}"));
    }
    if tokens.len() > N {
        let extra = tokens[N..].join(" ");
        return Err(if N == 0 {
            format!("{action} takes no arguments, not \"{extra}\"")
        } else {
            format!("{action} takes only {usage}, not also \"{extra}\"")
        });
    }
    Ok(tokens.try_into().expect("the length was checked"))
}

fn key(name: &str) -> Result<Key, String> {
    Key::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Key::ALL.iter().map(|k| k.name()).collect();
        format!("unknown key \"{name}\" (one of {})", names.join(", "))
    })
}

fn setting_name(name: &str) -> Result<String, String> {
    let identifier = |segment: &str| {
        let mut chars = segment.chars();
        matches!(chars.next(), Some('a'..='z'))
            && chars.all(|c| matches!(c, 'a'..='z' | '0'..='9' | '_'))
    };
    if name.split('.').all(identifier) {
        Ok(name.to_owned())
    } else {
        Err(format!(
            "bad setting name \"{name}\": dotted lowercase identifiers, such as ao.half_res"
        ))
    }
}

fn value(token: &str) -> Result<Value, String> {
    Ok(match token {
        "true" => Value::Bool(true),
        "false" => Value::Bool(false),
        "inf" | "+inf" => Value::Number(f64::INFINITY),
        "-inf" => Value::Number(f64::NEG_INFINITY),
        _ if token.starts_with(|c: char| c.is_ascii_alphabetic()) => Value::Word(token.to_owned()),
        _ => Value::Number(decimal(token).ok_or_else(|| {
            format!(
                "bad value \"{token}\": a number, true, false or a word that starts with a letter"
            )
        })?),
    })
}

fn size(token: &str, what: &str) -> Result<u32, String> {
    match token.parse::<u32>() {
        Ok(n) if n > 0 && token.bytes().all(|b| b.is_ascii_digit()) => Ok(n),
        _ => Err(format!(
            "{what} must be a positive whole number, not \"{token}\""
        )),
    }
}

fn rest_of_line<'a>(action: &str, rest: &'a str, usage: &str) -> Result<&'a str, String> {
    if rest.is_empty() {
        Err(format!("{action} needs {usage}"))
    } else {
        Ok(rest)
    }
}

/// `rest` is the line after the time, trimmed.
fn parse_action(rest: &str) -> Result<Action, String> {
    let (name, rest) = next_token(rest);
    Ok(match name {
        "" => return Err("no action after the time".to_owned()),
        "orbit" | "pan" | "look" => {
            let [dx, dy] = args(name, rest, "DX and DY")?;
            let (dx, dy) = (
                number(dx, &format!("{name} DX"))?,
                number(dy, &format!("{name} DY"))?,
            );
            match name {
                "orbit" => Action::Orbit { dx, dy },
                "pan" => Action::Pan { dx, dy },
                _ => Action::Look { dx, dy },
            }
        }
        "dolly" => {
            let [steps] = args(name, rest, "STEPS")?;
            Action::Dolly {
                steps: number(steps, "dolly STEPS")?,
            }
        }
        "key" => {
            let [direction, name] = args("key", rest, "down or up and a key name")?;
            match direction {
                "down" => Action::KeyDown(key(name)?),
                "up" => Action::KeyUp(key(name)?),
                _ => return Err(format!("key takes down or up, not \"{direction}\"")),
            }
        }
        "press" => {
            let [name] = args(name, rest, "a key name")?;
            Action::Press(key(name)?)
        }
        "view" => {
            let [name] = args(name, rest, "a view name")?;
            Action::View(View::from_name(name).ok_or_else(|| {
                let names: Vec<&str> = View::ALL.iter().map(|v| v.name()).collect();
                format!("unknown view \"{name}\" (one of {})", names.join(", "))
            })?)
        }
        "click" => {
            let [setting] = args(name, rest, "a setting NAME")?;
            Action::Click(setting_name(setting)?)
        }
        "set" => {
            let [setting, v] = args(name, rest, "a setting NAME and a VALUE")?;
            Action::Set {
                name: setting_name(setting)?,
                value: value(v)?,
            }
        }
        "resize" => {
            let [width, height] = args(name, rest, "W and H")?;
            Action::Resize {
                width: size(width, "resize W")?,
                height: size(height, "resize H")?,
            }
        }
        "open" => Action::Open(rest_of_line(name, rest, "a PATH")?.into()),
        "screenshot" => Action::Screenshot(rest_of_line(name, rest, "a PATH")?.into()),
        "log" => Action::Log(rest.to_owned()),
        "quit" => {
            let [] = args(name, rest, "")?;
            Action::Quit
        }
        _ => {
            return Err(format!(
                "unknown action \"{name}\" (one of {})",
                ACTIONS.join(", ")
            ))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Script {
        Script::parse(text, "demo.txt").unwrap_or_else(|e| panic!("{e}"))
    }

    fn error(text: &str) -> String {
        match Script::parse(text, "demo.txt") {
            Ok(script) => panic!("{text:?} parsed: {:?}", script.events()),
            Err(e) => e.to_string(),
        }
    }

    fn timed(script: &Script) -> Vec<(Time, Action)> {
        script
            .events()
            .iter()
            .map(|e| (e.time, e.action.clone()))
            .collect()
    }

    #[test]
    fn every_action_parses_to_its_event() {
        let script = parse(
            "0 view ao\n\
             0 orbit 12 -3.5\n\
             1 pan -4 2e1\n\
             2 dolly -1.5\n\
             3 look 0.25 .5\n\
             4 key down w\n\
             5 key up shift\n\
             6 press f\n\
             0.2s view ao-temporal\n\
             7 click ao.half_res\n\
             8 set pt.target_spp 64\n\
             8 set ao.radius inf\n\
             8 set ao.filter full\n\
             8 set ao.interleave false\n\
             9 resize 640 360\n\
             10 open scenes/a.gltf\n\
             11 screenshot out/shot.png\n\
             12 log  half res on\n\
             1 s quit\n",
        );
        use Action::*;
        use Time::{Frame, Seconds};
        let expected = vec![
            (Frame(0), View(super::View::Ao)),
            (Frame(0), Orbit { dx: 12.0, dy: -3.5 }),
            (Frame(1), Pan { dx: -4.0, dy: 20.0 }),
            (Frame(2), Dolly { steps: -1.5 }),
            (Frame(3), Look { dx: 0.25, dy: 0.5 }),
            (Frame(4), KeyDown(Key::W)),
            (Frame(5), KeyUp(Key::Shift)),
            (Frame(6), Press(Key::F)),
            (Seconds(0.2), View(super::View::AoTemporal)),
            (Frame(7), Click("ao.half_res".into())),
            (
                Frame(8),
                Set {
                    name: "pt.target_spp".into(),
                    value: Value::Number(64.0),
                },
            ),
            (
                Frame(8),
                Set {
                    name: "ao.radius".into(),
                    value: Value::Number(f64::INFINITY),
                },
            ),
            (
                Frame(8),
                Set {
                    name: "ao.filter".into(),
                    value: Value::Word("full".into()),
                },
            ),
            (
                Frame(8),
                Set {
                    name: "ao.interleave".into(),
                    value: Value::Bool(false),
                },
            ),
            (
                Frame(9),
                Resize {
                    width: 640,
                    height: 360,
                },
            ),
            (Frame(10), Open("scenes/a.gltf".into())),
            (Frame(11), Screenshot("out/shot.png".into())),
            (Frame(12), Log("half res on".into())),
            (Seconds(1.0), Quit),
        ];
        assert_eq!(timed(&script), expected);
        let lines: Vec<usize> = script.events().iter().map(|e| e.line).collect();
        assert_eq!(lines, (1..=19).collect::<Vec<_>>());
        assert_eq!(script.source_name(), "demo.txt");
    }

    #[test]
    fn every_key_and_view_name_round_trips() {
        for key in Key::ALL {
            let script = parse(&format!("0 press {}", key.name()));
            assert_eq!(script.events()[0].action, Action::Press(key));
        }
        for view in View::ALL {
            let script = parse(&format!("0 view {}", view.name()));
            assert_eq!(script.events()[0].action, Action::View(view));
        }
    }

    #[test]
    fn frames_and_seconds_schedule_to_their_frames_at_60_fps() {
        let script = parse(
            "0 log a\n\
             0.5s log b\n\
             1s log c\n\
             45 log d\n\
             2 s log e\n",
        );
        let mut scheduler = script.scheduler(HEADLESS_FRAME_DT);
        let frames: Vec<u64> = script
            .events()
            .iter()
            .map(|e| e.time.frame(HEADLESS_FRAME_DT))
            .collect();
        assert_eq!(frames, [0, 30, 60, 45, 120]);
        assert_eq!(scheduler.last_frame(), Some(120));

        let logs = |events: Vec<Event>| -> Vec<String> {
            events
                .into_iter()
                .map(|e| match e.action {
                    Action::Log(text) => text,
                    other => panic!("{other:?}"),
                })
                .collect()
        };
        assert_eq!(logs(scheduler.due(0)), ["a"]);
        assert_eq!(logs(scheduler.due(29)), Vec::<String>::new());
        assert_eq!(logs(scheduler.due(30)), ["b"]);
        // Frames 31..99 skipped: c (frame 60) and d (frame 45) both come now, in file order.
        assert_eq!(logs(scheduler.due(100)), ["c", "d"]);
        assert_eq!(logs(scheduler.due(100)), Vec::<String>::new());
        assert!(!scheduler.finished());
        assert_eq!(logs(scheduler.due(119)), Vec::<String>::new());
        assert_eq!(logs(scheduler.due(120)), ["e"]);
        assert!(scheduler.finished());
        assert_eq!(logs(scheduler.due(1000)), Vec::<String>::new());
    }

    #[test]
    fn each_event_fires_exactly_once_whatever_frames_are_skipped() {
        let script = parse(
            "0 orbit 1 0\n0 orbit 2 0\n3 orbit 3 0\n0.1s orbit 4 0\n7 orbit 5 0\n\
             0.25s orbit 6 0\n30 orbit 7 0\n0.5s orbit 8 0\n",
        );
        for step in [1, 2, 3, 7, 16, 29, 31, 1000] {
            let mut scheduler = script.scheduler(HEADLESS_FRAME_DT);
            let mut fired = Vec::new();
            let mut frame = 0;
            while !scheduler.finished() {
                for event in scheduler.due(frame) {
                    let at = event.time.frame(HEADLESS_FRAME_DT);
                    assert!(at <= frame, "{event:?} fired at {frame}, before its frame");
                    assert!(at + step > frame, "{event:?} fired at {frame}, a call late");
                    fired.push(event.line);
                }
                frame += step;
                assert!(frame < 10_000, "the scheduler never finishes");
            }
            fired.sort_unstable();
            assert_eq!(fired, (1..=8).collect::<Vec<_>>(), "step {step}");
        }
    }

    #[test]
    fn seconds_on_a_frame_fall_on_that_frame() {
        for k in 0..=6000u64 {
            let t = k as f64 / 60.0;
            let script = parse(&format!("{t}s quit"));
            assert_eq!(script.events()[0].time.frame(HEADLESS_FRAME_DT), k, "{t}s");
            assert_eq!(
                Time::Seconds(t + 1e-4).frame(HEADLESS_FRAME_DT),
                k + 1,
                "{t}s"
            );
        }
        assert_eq!(Time::Seconds(0.5).frame(1.0 / 30.0), 15);
        assert_eq!(Time::Seconds(0.01).frame(HEADLESS_FRAME_DT), 1);
    }

    #[test]
    fn an_empty_script_is_finished_at_once() {
        let script = parse("# nothing\n\n");
        let mut scheduler = script.scheduler(HEADLESS_FRAME_DT);
        assert!(scheduler.finished());
        assert_eq!(scheduler.last_frame(), None);
        assert!(scheduler.due(0).is_empty());
    }

    #[test]
    fn errors_name_the_file_the_line_the_text_and_the_problem() {
        let cases = [
            (
                "0 log ok\n\n# c\n3 orbitt 1 2\n",
                "demo.txt:4: \"3 orbitt 1 2\": unknown action \"orbitt\"",
            ),
            (
                "3 orbit 3",
                "demo.txt:1: \"3 orbit 3\": orbit needs DX and DY",
            ),
            (
                "0 set ao.radius",
                "demo.txt:1: \"0 set ao.radius\": set needs",
            ),
            ("0 press", "demo.txt:1: \"0 press\": press needs a key name"),
            (
                "0 open   # where?",
                "demo.txt:1: \"0 open\": open needs a PATH",
            ),
            (
                "0 quit now",
                "demo.txt:1: \"0 quit now\": quit takes no arguments",
            ),
            ("0 dolly 1 2", "dolly takes only STEPS, not also \"2\""),
            (
                "0 log\n1 dolly lots",
                "demo.txt:2: \"1 dolly lots\": dolly STEPS must be a number, not \"lots\"",
            ),
            ("0 orbit 1 inf", "orbit DY must be a number, not \"inf\""),
            ("0 pan 1e999 0", "pan DX must be a number"),
            ("0 set pt.target_spp 6x4", "bad value \"6x4\""),
            (
                "0 resize -640 480",
                "demo.txt:1: \"0 resize -640 480\": resize W must be a positive whole number",
            ),
            ("0 resize 640 0", "resize H must be a positive whole number"),
            (
                "0 resize 640.5 480",
                "resize W must be a positive whole number",
            ),
            (
                "10 quit\n\n5 quit",
                "demo.txt:3: \"5 quit\": time goes backwards: frame 5 after frame 10 on line 1",
            ),
            (
                "0.5s log\n0 log\n0.25s log",
                "demo.txt:3: \"0.25s log\": time goes backwards: 0.25s after 0.5s on line 1",
            ),
            (
                "0 set AO.radius 1",
                "demo.txt:1: \"0 set AO.radius 1\": bad setting name \"AO.radius\"",
            ),
            ("0 click ao..half_res", "bad setting name \"ao..half_res\""),
            ("0 click ao.", "bad setting name"),
            ("0 click ao.2x", "bad setting name"),
            ("0 click ao-half", "bad setting name"),
            ("orbit 3 4", "demo.txt:1: \"orbit 3 4\": no time"),
            (
                "2.5 quit",
                "bad time \"2.5\": a frame number is a whole number",
            ),
            ("-1 quit", "bad time \"-1\": times start at 0"),
            ("-1s quit", "bad time \"-1s\": seconds are a number from 0"),
            ("soon quit", "bad time \"soon\""),
            ("12", "demo.txt:1: \"12\": no action after the time"),
            ("0 key press w", "key takes down or up, not \"press\""),
            ("0 key down x", "unknown key \"x\""),
            ("0 view ao_raw", "unknown view \"ao_raw\""),
            ("0 Orbit 1 2", "unknown action \"Orbit\""),
        ];
        for (text, expected) in cases {
            let message = error(text);
            assert!(
                message.contains(expected),
                "{text:?}: {message:?} lacks {expected:?}"
            );
            assert!(message.starts_with("demo.txt:"), "{message}");
        }
    }

    #[test]
    fn frame_and_seconds_times_may_interleave() {
        let script = parse("30 log a\n0.1s log b\n30 log c\n0.1s log d");
        assert_eq!(script.events().len(), 4);
    }

    #[test]
    fn comments_and_blank_lines_are_ignored() {
        let script = parse(
            "\u{feff}# a header\r\n\
             \r\n\
             \t   \n\
             0 orbit 1 2   # drag right\r\n\
             #0 quit\n\
             \n\
             \x20 5   log   two words  # not this\n",
        );
        assert_eq!(
            timed(&script),
            [
                (Time::Frame(0), Action::Orbit { dx: 1.0, dy: 2.0 }),
                (Time::Frame(5), Action::Log("two words".into())),
            ]
        );
        let lines: Vec<usize> = script.events().iter().map(|e| e.line).collect();
        assert_eq!(lines, [4, 7]);
    }

    #[test]
    fn paths_keep_their_spaces() {
        let script = parse(
            "0 open   my scenes/the  helmet.glb   # comment\n\
             1 screenshot out dir/shot 1.png\n",
        );
        assert_eq!(
            timed(&script),
            [
                (
                    Time::Frame(0),
                    Action::Open("my scenes/the  helmet.glb".into())
                ),
                (
                    Time::Frame(1),
                    Action::Screenshot("out dir/shot 1.png".into())
                ),
            ]
        );
    }

    #[test]
    fn load_reads_a_file_and_names_it_in_errors() {
        let dir = std::env::temp_dir().join(format!("vkrt-script-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good.txt");
        std::fs::write(&good, "0 view depth\n0.5s quit\n").unwrap();
        let script = Script::load(&good).unwrap();
        assert_eq!(script.source_name(), good.display().to_string());
        assert_eq!(script.events().len(), 2);

        let bad = dir.join("bad.txt");
        std::fs::write(&bad, "0 view depth\n\n1 fly\n").unwrap();
        let message = Script::load(&bad).unwrap_err().to_string();
        assert!(
            message.starts_with(&format!("{}:3: \"1 fly\": unknown action", bad.display())),
            "{message}"
        );

        let missing = dir.join("missing.txt");
        match Script::load(&missing) {
            Err(ScriptError::Io { path, .. }) => assert_eq!(path, missing),
            other => panic!("{other:?}"),
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
