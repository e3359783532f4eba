//! Writing a file whole or not at all: both image writers write a temporary sibling and rename it
//! into place, so a reader never sees a half-written image.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::atomic::{AtomicU32, Ordering};

use super::OutputError;

/// Writes through `write` into a temporary sibling of `path`, then renames it into place. The
/// temporary is removed on any failure; it is in the same directory so the rename cannot cross
/// file systems.
pub(super) fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    // Unique per process and call, so concurrent writers of one name never share a temporary.
    static COUNTER: AtomicU32 = AtomicU32::new(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(
        ".{name}.{}-{}.tmp",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let io = |action: &'static str| {
        move |source| OutputError::Io {
            path: path.to_owned(),
            action,
            source,
        }
    };

    let file = File::create(&tmp).map_err(io("creating a temporary file"))?;
    let result = (|| {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        let file = out
            .into_inner()
            .map_err(|e| e.into_error())
            .map_err(io("writing"))?;
        file.sync_all().map_err(io("writing"))?;
        drop(file);
        std::fs::rename(&tmp, path).map_err(io("renaming the temporary file into place"))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
