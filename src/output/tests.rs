//! What the writers' tests share (a scratch directory, a typical `ImageMeta`), and the tests of
//! behaviour both writers have in common: failures name the path and leave nothing behind.

use std::path::PathBuf;

use super::*;

/// A fresh, empty directory under the system temp dir, removed when dropped.
pub(crate) struct TempDir(pub(crate) PathBuf);
impl TempDir {
    pub(crate) fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("vkrt-output-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
    pub(super) fn entries(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

pub(super) fn meta() -> ImageMeta {
    ImageMeta {
        sampler: "sobol".into(),
        spp: 1024,
        seed: 0xdead_beef,
        scene: "cornell ü".into(),
        max_depth: 8,
        denoiser: String::new(),
        attributes: Vec::new(),
    }
}

#[test]
fn missing_directory_fails_naming_the_path_and_leaves_nothing() {
    let dir = TempDir::new("missing");
    let missing = dir.0.join("no/such/dir");
    for (path, result) in [
        (
            missing.join("a.exr"),
            write_exr(&missing.join("a.exr"), 1, 1, &[0.0; 4], &meta()),
        ),
        (
            missing.join("a.png"),
            write_png(&missing.join("a.png"), 1, 1, &[0.0; 4]),
        ),
    ] {
        let e = result.unwrap_err();
        assert!(matches!(e, OutputError::Io { .. }), "{e:?}");
        assert!(e.to_string().contains(&path.display().to_string()), "{e}");
    }
    assert!(dir.entries().is_empty());
}

#[test]
fn failed_rename_removes_the_temporary() {
    // The target is a directory, so everything up to the rename succeeds and the rename fails.
    let dir = TempDir::new("rename");
    let target = dir.0.join("taken.exr");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep"), b"x").unwrap();
    let e = write_exr(&target, 2, 1, &[1.0; 8], &meta()).unwrap_err();
    assert!(
        matches!(e, OutputError::Io { .. }) && e.to_string().contains("taken.exr"),
        "{e}"
    );
    assert_eq!(dir.entries(), ["taken.exr"]);
    let e = write_png(&target, 2, 1, &[1.0; 8]).unwrap_err();
    assert!(matches!(e, OutputError::Io { .. }), "{e}");
    assert_eq!(dir.entries(), ["taken.exr"]);
}

#[test]
fn wrong_buffer_size_is_rejected_before_touching_disk() {
    let dir = TempDir::new("size");
    let path = dir.0.join("a.exr");
    let e = write_exr(&path, 2, 2, &[0.0; 15], &meta()).unwrap_err();
    assert!(
        matches!(e, OutputError::BadSize { len: 15, .. }) && e.to_string().contains("a.exr"),
        "{e}"
    );
    assert!(matches!(
        write_png(&path, 0, 0, &[]),
        Err(OutputError::BadSize { .. })
    ));
    assert!(dir.entries().is_empty());
}
