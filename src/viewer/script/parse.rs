//! The text of one line, after its comment is gone, turned into a time and an action. Every
//! message here is the `what` of a `ScriptError::Parse`; `Script::parse` adds the file, the line
//! and the text, and checks the order of times across lines.

use super::event::{Action, Key, Time, Value, View};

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

/// The first whitespace-separated token and the rest, without its leading whitespace.
fn next_token(s: &str) -> (&str, &str) {
    match s.split_once(char::is_whitespace) {
        Some((token, rest)) => (token, rest.trim_start()),
        None => (s, ""),
    }
}

pub(super) fn parse_time(content: &str) -> Result<(Time, &str), String> {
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
pub(super) fn parse_action(rest: &str) -> Result<Action, String> {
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
