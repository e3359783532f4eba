//! Which image format a path asks for, by its extension: the front ends pick a writer with it
//! before anything is rendered, so a bad name fails early.

use std::path::Path;

use super::OutputError;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    Exr,
    Png,
}

impl OutputFormat {
    pub fn from_path(path: &Path) -> Result<OutputFormat, OutputError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("exr") => Ok(OutputFormat::Exr),
            Some("png") => Ok(OutputFormat::Png),
            _ => Err(OutputError::UnknownExtension {
                path: path.to_owned(),
            }),
        }
    }
}

/// The outputs' paths, comma-separated, for a summary line.
pub fn paths_text(outputs: &[(std::path::PathBuf, OutputFormat)]) -> String {
    (outputs.iter())
        .map(|(p, _)| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_from_extension() {
        assert_eq!(
            OutputFormat::from_path(Path::new("a/b.exr")).unwrap(),
            OutputFormat::Exr
        );
        assert_eq!(
            OutputFormat::from_path(Path::new("B.PNG")).unwrap(),
            OutputFormat::Png
        );
        assert_eq!(
            OutputFormat::from_path(Path::new("c.Exr")).unwrap(),
            OutputFormat::Exr
        );
        for bad in ["out.jpg", "out", "exr", "out.exr.tmp"] {
            let e = OutputFormat::from_path(Path::new(bad)).unwrap_err();
            let msg = e.to_string();
            assert!(matches!(e, OutputError::UnknownExtension { .. }));
            assert!(
                msg.contains(bad) && msg.contains(".exr") && msg.contains(".png"),
                "{msg}"
            );
        }
    }
}
