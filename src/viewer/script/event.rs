//! What one line of a script means: its time and its action, with the names of the keys and views
//! a script can use. Kept apart from the parser so that the viewer, which only consumes events,
//! reads their vocabulary without the text handling around it.

use std::path::PathBuf;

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
    /// The path tracer's noise: each pixel's relative standard error, in false colour.
    Noise,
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
    pub const ALL: [View; 12] = [
        View::PathTraced,
        View::SvgfVariance,
        View::SvgfHistory,
        View::Noise,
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
            View::Noise => "pt-noise",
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
            View::PathTraced | View::SvgfVariance | View::SvgfHistory | View::Noise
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
