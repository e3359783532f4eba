//! What a buffer's or an image's URI refers to: a data URI's payload, or a file under the glTF
//! file's folder. A scene from an untrusted source (a render farm, a pull request's test scene)
//! must not read whatever the process can read and render it into an image, so a URI that leaves
//! the folder (an absolute path, a `file:` URI, a `..` that climbs out, or a symbolic link that
//! points out) is refused unless the caller allows it ([`ModelFolder::allow_outside`]).

use std::path::{Component, Path, PathBuf};

use base64::engine::general_purpose::{GeneralPurpose, GeneralPurposeConfig};
use base64::engine::DecodePaddingMode;
use base64::Engine as _;

/// Standard base64 that accepts data with or without its `=` padding (writers differ).
const BASE64: GeneralPurpose = GeneralPurpose::new(
    &base64::alphabet::STANDARD,
    GeneralPurposeConfig::new().with_decode_padding_mode(DecodePaddingMode::Indifferent),
);

/// The folder a glTF file's relative URIs resolve under, and whether they may leave it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ModelFolder<'a> {
    /// The glTF file's folder (empty for a file named without one: the working directory).
    pub dir: &'a Path,
    /// Read absolute paths, `file:` URIs and paths that leave `dir` (`--allow-outside-paths`).
    pub allow_outside: bool,
}

/// Percent-decodes a URI reference (RFC 3986): "%20" becomes a space; a '%' not followed by two
/// hex digits is kept as it is.
pub(crate) fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// For messages: a data URI is shown by its media type only, never its payload.
pub(crate) fn describe_uri(uri: &str) -> String {
    if let Some(rest) = uri.strip_prefix("data:") {
        let header = rest.split(',').next().unwrap_or("");
        format!(
            "data URI ({})",
            if header.is_empty() { "no type" } else { header }
        )
    } else {
        format!("'{uri}'")
    }
}

/// Reads what a URI refers to. The error is a message without the object, for the caller to
/// place.
pub(crate) fn read_uri(uri: &str, folder: ModelFolder) -> Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        return read_data_uri(rest);
    }
    let path = resolve(uri, folder)?;
    std::fs::read(&path).map_err(|e| {
        format!(
            "cannot read {} ({}): {e}",
            describe_uri(uri),
            path.display()
        )
    })
}

fn read_data_uri(rest: &str) -> Result<Vec<u8>, String> {
    let Some((header, payload)) = rest.split_once(',') else {
        return Err("data URI has no ',' before its data".into());
    };
    if header.ends_with(";base64") {
        BASE64
            .decode(payload.trim())
            .map_err(|e| format!("data URI is not valid base64: {e}"))
    } else {
        Ok(percent_decode(payload).into_bytes())
    }
}

/// The file a URI (not a data URI) names, once it is known to be one the folder's policy
/// allows.
fn resolve(uri: &str, folder: ModelFolder) -> Result<PathBuf, String> {
    let refuse = |what: &str| {
        Err(format!(
            "URI {} {what}, outside the model's folder ({}); vkrt reads only files under the \
             glTF file's folder unless --allow-outside-paths is given",
            describe_uri(uri),
            shown(folder.dir)
        ))
    };
    if let Some((scheme, rest)) = uri.split_once(':') {
        // A one-letter "scheme" is a Windows drive (an absolute path, refused below); anything
        // longer is a real URL.
        let is_scheme = scheme.len() > 1
            && scheme
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c));
        if is_scheme && scheme.eq_ignore_ascii_case("file") {
            if !folder.allow_outside {
                return refuse("is a file: URI, which can name any file");
            }
            return Ok(file_uri_path(rest));
        }
        if is_scheme {
            return Err(format!(
                "URI {} has a scheme ('{scheme}:'); only relative paths and data URIs are supported",
                describe_uri(uri)
            ));
        }
    }
    // Decoded first: "%2e%2e/" is "../", and "%2F" a separator, to the file system.
    let decoded = percent_decode(uri);
    let relative = Path::new(&decoded);
    if folder.allow_outside {
        return Ok(folder.dir.join(relative));
    }
    if is_absolute(&decoded) {
        return refuse("is an absolute path");
    }
    if climbs_out(relative) {
        return refuse("climbs out with '..'");
    }
    let path = folder.dir.join(relative);
    // A link inside the folder may point anywhere (git keeps symbolic links), so the file read is
    // the one its links resolve to, checked to be inside: a path that cannot be resolved is not
    // read at all (a link to a pipe under /proc opens but does not resolve), and a link swapped
    // after the check changes nothing.
    let dir = if folder.dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        folder.dir
    };
    let unreadable = |e: std::io::Error| {
        format!(
            "cannot read {} ({}): {e}",
            describe_uri(uri),
            path.display()
        )
    };
    let real_dir = dir.canonicalize().map_err(unreadable)?;
    let real = path.canonicalize().map_err(unreadable)?;
    if !real.starts_with(&real_dir) {
        return refuse(&format!(
            "resolves through a symbolic link to {}",
            real.display()
        ));
    }
    Ok(real)
}

/// `/p`, `\p` (and so UNC paths) and `C:...` all name a file wherever the model is, on some
/// system.
fn is_absolute(path: &str) -> bool {
    let b = path.as_bytes();
    path.starts_with(['/', '\\']) || (b.len() >= 2 && b[0].is_ascii_alphabetic() && b[1] == b':')
}

/// Whether some prefix of the relative path is above its start ("a/../../b" is; "a/../b" is not).
fn climbs_out(relative: &Path) -> bool {
    let mut depth = 0i64;
    for c in relative.components() {
        match c {
            Component::Normal(_) => depth += 1,
            Component::ParentDir => {
                depth -= 1;
                if depth < 0 {
                    return true;
                }
            }
            Component::CurDir => {}
            Component::RootDir | Component::Prefix(_) => return true,
        }
    }
    false
}

/// The path of a `file:` URI's remainder (RFC 8089): `///p`, `//localhost/p` and `/p` are all
/// `/p`; percent-encoding is decoded.
fn file_uri_path(rest: &str) -> PathBuf {
    let rest = rest
        .strip_prefix("//localhost")
        .or_else(|| rest.strip_prefix("//"))
        .unwrap_or(rest);
    PathBuf::from(percent_decode(rest))
}

fn shown(dir: &Path) -> String {
    if dir.as_os_str().is_empty() {
        ".".into()
    } else {
        dir.display().to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The working directory's policy, as for a glTF file named without a folder.
    fn inside() -> ModelFolder<'static> {
        ModelFolder {
            dir: Path::new(""),
            allow_outside: false,
        }
    }

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("my%20file%2Ebin"), "my file.bin");
        assert_eq!(percent_decode("100%"), "100%");
        assert_eq!(percent_decode("a%2"), "a%2");
        assert_eq!(percent_decode("a%zzb"), "a%zzb");
        assert_eq!(percent_decode("%C3%A9t%C3%A9.png"), "été.png");
    }

    #[test]
    fn data_uris() {
        assert_eq!(
            read_uri("data:application/octet-stream;base64,AAEC", inside()).unwrap(),
            [0, 1, 2]
        );
        assert_eq!(read_uri("data:;base64,AAE", inside()).unwrap(), [0, 1]);
        assert_eq!(read_uri("data:,a%20b", inside()).unwrap(), b"a b");
        assert!(read_uri("data:;base64,@@@", inside())
            .unwrap_err()
            .contains("not valid base64"));
        assert!(read_uri("https://example.com/x.bin", inside())
            .unwrap_err()
            .contains("scheme"));
    }

    #[test]
    fn paths_that_leave_the_folder_are_refused_by_default() {
        for (uri, why) in [
            ("/etc/passwd", "absolute path"),
            ("%2Fetc/passwd", "absolute path"),
            ("\\etc\\passwd", "absolute path"),
            ("C:/Windows/win.ini", "absolute path"),
            ("file:///etc/passwd", "file: URI"),
            ("FILE:/etc/passwd", "file: URI"),
            ("../x.bin", "climbs out"),
            ("a/../../x.bin", "climbs out"),
            ("%2e%2e/x.bin", "climbs out"),
            ("./a/b/../../../x.bin", "climbs out"),
        ] {
            let e = resolve(uri, inside()).unwrap_err();
            assert!(e.contains(why), "{uri}: {e}");
            assert!(
                e.contains(uri) && e.contains("--allow-outside-paths"),
                "{e}"
            );
        }
        for uri in [
            "x.bin",
            "a/../x.bin",
            "./a/x.bin",
            "a/b/../../x.bin",
            "..x.bin",
        ] {
            // Inside the folder: not refused, only missing.
            let e = resolve(uri, inside()).unwrap_err();
            assert!(e.starts_with(&format!("cannot read '{uri}'")), "{uri}: {e}");
        }
    }

    #[test]
    fn allowed_outside_paths_resolve_as_written() {
        let anywhere = ModelFolder {
            dir: Path::new("models/m"),
            allow_outside: true,
        };
        assert_eq!(
            resolve("file:///etc/my%20passwd", anywhere).unwrap(),
            Path::new("/etc/my passwd")
        );
        assert_eq!(
            resolve("file://localhost/etc/x", anywhere).unwrap(),
            Path::new("/etc/x")
        );
        assert_eq!(
            resolve("/etc/passwd", anywhere).unwrap(),
            Path::new("/etc/passwd")
        );
        assert_eq!(
            resolve("../x.bin", anywhere).unwrap(),
            Path::new("models/m/../x.bin")
        );
        assert!(resolve("https://example.com/x", anywhere)
            .unwrap_err()
            .contains("scheme"));
    }
}
