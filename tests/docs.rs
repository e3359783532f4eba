//! The code samples of docs/architecture.md are the source, not a copy of it that drifts: every
//! ```rust block opens with `// src/PATH.rs`, the file it is taken from, and each run of lines
//! between `// ...` elisions must occur in that file as it is, line after line (whitespace at
//! either end and empty lines aside). A sample that no longer matches fails here, naming the file,
//! the line that is gone and where the block is in the doc: update the doc with the code.
//! CPU only.

use std::path::Path;

/// The architecture doc, from the repository root.
const DOC: &str = "docs/architecture.md";
/// The line that elides source between two runs of a sample.
const ELISION: &str = "// ...";

/// One ```rust block of the doc.
struct Block {
    /// The 1-based line of its opening fence in the doc.
    line: usize,
    /// The file its first line names (`// src/...rs`), if it names one.
    file: Option<String>,
    /// Its lines after that first one, as written.
    body: Vec<String>,
}

fn rust_blocks(doc: &str) -> Vec<Block> {
    let mut blocks = Vec::new();
    let mut open: Option<(usize, Vec<String>)> = None;
    for (i, line) in doc.lines().enumerate() {
        let fence = line.trim();
        match &mut open {
            None if fence == "```rust" => open = Some((i + 1, Vec::new())),
            None => {}
            Some(_) if fence == "```" => {
                let (line, mut lines) = open.take().expect("open block");
                let file = lines
                    .first()
                    .and_then(|l| l.trim().strip_prefix("// "))
                    .filter(|f| f.starts_with("src/") && f.ends_with(".rs") && !f.contains(' '))
                    .map(str::to_owned);
                if file.is_some() {
                    lines.remove(0);
                }
                blocks.push(Block {
                    line,
                    file,
                    body: lines,
                });
            }
            Some((_, lines)) => lines.push(line.to_owned()),
        }
    }
    blocks
}

/// Trimmed and without empty lines: the comparison ignores indentation and blank lines.
fn significant<'s>(lines: impl IntoIterator<Item = &'s str>) -> Vec<&'s str> {
    lines
        .into_iter()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect()
}

/// The longest prefix of `run` that occurs contiguously somewhere in `source`.
fn longest_matching_prefix(run: &[&str], source: &[&str]) -> usize {
    (0..source.len())
        .map(|start| {
            run.iter()
                .zip(&source[start..])
                .take_while(|(a, b)| a == b)
                .count()
        })
        .max()
        .unwrap_or(0)
}

/// Every way `doc`'s rust samples differ from the files they name (files read from the
/// repository root); empty when each is the source.
fn check_samples(doc: &str) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut errors = Vec::new();
    for block in rust_blocks(doc) {
        let at = format!("{DOC}:{}", block.line);
        let Some(file) = &block.file else {
            errors.push(format!(
                "{at}: a ```rust block must open with `// src/PATH.rs`, the file it is taken from"
            ));
            continue;
        };
        let text = match std::fs::read_to_string(root.join(file)) {
            Ok(text) => text,
            Err(e) => {
                errors.push(format!("{at}: {file}: {e}"));
                continue;
            }
        };
        let source = significant(text.lines());
        let lines: Vec<&str> = block.body.iter().map(String::as_str).collect();
        for run in lines.split(|l| l.trim() == ELISION) {
            let run = significant(run.iter().copied());
            if run.is_empty() {
                continue;
            }
            let found = longest_matching_prefix(&run, &source);
            if found < run.len() {
                errors.push(format!(
                    "{at}: the sample from {file} has a line that is not there \
                     (after the {found} lines before it in the same run): `{}`",
                    run[found]
                ));
            }
        }
    }
    errors
}

fn read_doc() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(DOC);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn architecture_code_samples_are_the_source() {
    let doc = read_doc();
    let blocks = rust_blocks(&doc);
    assert!(
        blocks.len() >= 3,
        "{DOC} has {} ```rust blocks; the how-tos need at least 3",
        blocks.len()
    );
    let errors = check_samples(&doc);
    assert!(
        errors.is_empty(),
        "{DOC}'s code samples drifted from the source:\n{}",
        errors.join("\n")
    );
}

/// Negative controls: the check sees a changed line, a sample run that joins lines which are not
/// contiguous in the source (an elision taken out), and a block that names no file.
#[test]
fn architecture_sample_check_catches_planted_drift() {
    let doc = read_doc();
    let lines: Vec<&str> = doc.lines().collect();
    let blocks = rust_blocks(&doc);
    let first = blocks.first().expect("a rust block");
    let file = first.file.clone().expect("the block names its file");

    // One code line of the first block, changed (its first line after the file comment that is
    // neither empty nor an elision).
    let offset = first
        .body
        .iter()
        .position(|l| !l.trim().is_empty() && l.trim() != ELISION)
        .expect("a code line");
    // The fence is the doc's line `line` (1-based), so index `line` is the file comment.
    let doc_index = first.line + 1 + offset;
    assert_eq!(lines[doc_index], first.body[offset]);
    let mut changed: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    changed[doc_index] = format!("{} /* drifted */", lines[doc_index]);
    let errors = check_samples(&changed.join("\n"));
    assert_eq!(errors.len(), 1, "one planted drift, one error: {errors:?}");
    let want_at = format!("{DOC}:{}", first.line);
    assert!(
        errors[0].contains(&want_at)
            && errors[0].contains(&file)
            && errors[0].contains("/* drifted */"),
        "the error names the block, the file and the line: {}",
        errors[0]
    );

    // An elision taken out: its neighbours are not adjacent in the source.
    let elision = blocks
        .iter()
        .find_map(|b| {
            b.body
                .iter()
                .position(|l| l.trim() == ELISION)
                .map(|k| b.line + 1 + k)
        })
        .expect("some sample elides");
    let joined: Vec<&str> = lines
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != elision)
        .map(|(_, l)| *l)
        .collect();
    let errors = check_samples(&joined.join("\n"));
    assert_eq!(errors.len(), 1, "an elision removed: {errors:?}");

    // A block without its file comment.
    let unnamed = format!("{doc}\n```rust\nlet x = 1;\n```\n");
    let errors = check_samples(&unnamed);
    assert_eq!(errors.len(), 1, "an unnamed block: {errors:?}");
    assert!(errors[0].contains("must open with"), "{}", errors[0]);
}
