//! `vkrt test`'s manifest: TOML, with an optional `[defaults]` table and one `[[case]]` table per
//! render test. Paths are relative to the manifest's folder. docs/render-tests.md is the user's
//! description; every key is checked here, and an unknown one is an error naming the case.
//!
//! ```toml
//! [defaults]
//! width = 64
//! height = 48
//! spp = 64
//!
//! [[case]]
//! name = "cornell"
//! scene = "cornell"              # a built-in scene, or a glTF file
//! reference = "refs/cornell.exr"
//! alpha = 0.001                  # optional, this case's own
//! ```

use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// One render test.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    pub name: String,
    /// A built-in scene name, or a glTF file's path (resolved against the manifest's folder).
    pub scene: String,
    pub reference: PathBuf,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub max_depth: u32,
    pub seed: u32,
    pub camera: Option<String>,
    pub env: Option<String>,
    pub variant: Option<String>,
    pub time: Option<f32>,
    pub alpha: f64,
    pub block: u32,
    /// The reference's samples per pixel: what `--update` renders (default 4 x spp), and what
    /// a reference without a variance layer is taken to have (default: none, exact).
    pub reference_spp: Option<u32>,
}

impl Case {
    /// The samples `--update` renders the reference with.
    pub fn update_spp(&self) -> u32 {
        self.reference_spp.unwrap_or(self.spp.saturating_mul(4))
    }
}

pub struct Manifest {
    pub path: PathBuf,
    pub cases: Vec<Case>,
}

const BUILT_IN: [&str; 4] = ["cornell", "furnace", "lit_plane", "instances"];
const KEYS: [&str; 15] = [
    "name",
    "scene",
    "reference",
    "width",
    "height",
    "spp",
    "max_depth",
    "seed",
    "camera",
    "env",
    "variant",
    "time",
    "alpha",
    "block",
    "reference_spp",
];

/// A value of `key` in `case` (falling back to `defaults`), through `get`.
struct Lookup<'a> {
    path: &'a Path,
    what: String,
    case: &'a Table,
    defaults: &'a Table,
}

impl Lookup<'_> {
    fn raw(&self, key: &str) -> Option<&Value> {
        self.case.get(key).or_else(|| self.defaults.get(key))
    }

    fn fail(&self, key: &str, want: &str) -> String {
        format!(
            "{}: {}: {key} must be {want}",
            self.path.display(),
            self.what
        )
    }

    fn string(&self, key: &str) -> Result<Option<String>, String> {
        match self.raw(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.clone())),
            Some(_) => Err(self.fail(key, "a string")),
        }
    }

    fn int(&self, key: &str, min: i64, max: i64, default: i64) -> Result<i64, String> {
        match self.raw(key) {
            None => Ok(default),
            Some(Value::Integer(i)) if (min..=max).contains(i) => Ok(*i),
            Some(_) => Err(self.fail(key, &format!("an integer in {min}..={max}"))),
        }
    }

    fn float(
        &self,
        key: &str,
        ok: impl Fn(f64) -> bool,
        want: &str,
    ) -> Result<Option<f64>, String> {
        match self.raw(key) {
            None => Ok(None),
            Some(Value::Float(f)) if ok(*f) => Ok(Some(*f)),
            Some(Value::Integer(i)) if ok(*i as f64) => Ok(Some(*i as f64)),
            Some(_) => Err(self.fail(key, want)),
        }
    }
}

fn unknown_keys(path: &Path, what: &str, table: &Table, allowed: &[&str]) -> Result<(), String> {
    match table.keys().find(|k| !allowed.contains(&k.as_str())) {
        Some(k) => Err(format!(
            "{}: {what}: unknown key {k:?} (known: {})",
            path.display(),
            allowed.join(", ")
        )),
        None => Ok(()),
    }
}

/// Reads and checks the manifest at `path`: every case named once, with a scene that exists, and
/// (unless `update`) a reference that exists.
pub fn read(path: &Path, update: bool) -> Result<Manifest, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let root: Table = text.parse().map_err(|e: toml::de::Error| {
        format!("{}: {}", path.display(), e.to_string().trim_end())
    })?;
    unknown_keys(path, "the manifest", &root, &["defaults", "case"])?;
    let empty = Table::new();
    let defaults = match root.get("defaults") {
        None => &empty,
        Some(Value::Table(t)) => t,
        Some(_) => return Err(format!("{}: [defaults] must be a table", path.display())),
    };
    let defaults_keys: Vec<&str> = KEYS.iter().copied().filter(|k| *k != "name").collect();
    unknown_keys(path, "[defaults]", defaults, &defaults_keys)?;
    let Some(Value::Array(cases)) = root.get("case") else {
        return Err(format!(
            "{}: no [[case]] tables: nothing to test",
            path.display()
        ));
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut out: Vec<Case> = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        let Value::Table(case) = c else {
            return Err(format!("{}: case {i} is not a table", path.display()));
        };
        let named = match case.get("name") {
            Some(Value::String(s)) if !s.is_empty() => s.clone(),
            _ => {
                return Err(format!(
                    "{}: case {i} has no name (a string)",
                    path.display()
                ))
            }
        };
        let what = format!("case {named:?}");
        unknown_keys(path, &what, case, &KEYS)?;
        if out.iter().any(|c| c.name == named) {
            return Err(format!("{}: {what} is named twice", path.display()));
        }
        if named
            .chars()
            .any(|ch| !(ch.is_alphanumeric() || "-_.".contains(ch)))
        {
            return Err(format!(
                "{}: {what}: a name may hold letters, digits, '-', '_' and '.' (it names files)",
                path.display()
            ));
        }
        let l = Lookup {
            path,
            what: what.clone(),
            case,
            defaults,
        };
        let scene = l.string("scene")?.ok_or_else(|| l.fail("scene", "given"))?;
        let scene = match BUILT_IN.contains(&scene.as_str()) {
            true => scene,
            false => {
                let file = dir.join(&scene);
                if !file.is_file() {
                    return Err(format!(
                        "{}: {what}: scene {} does not exist",
                        path.display(),
                        file.display()
                    ));
                }
                file.display().to_string()
            }
        };
        let reference = dir.join(
            l.string("reference")?
                .ok_or_else(|| l.fail("reference", "given"))?,
        );
        let side = |key: &str, default: i64| l.int(key, 1, 16384, default).map(|v| v as u32);
        out.push(Case {
            name: named,
            scene,
            reference,
            width: side("width", 64)?,
            height: side("height", 48)?,
            spp: l.int("spp", 2, 1 << 20, 64)? as u32,
            max_depth: l.int("max_depth", 1, 1024, 8)? as u32,
            seed: l.int("seed", 0, u32::MAX as i64, 1)? as u32,
            camera: l.string("camera")?,
            env: l.string("env")?,
            variant: l.string("variant")?,
            time: l
                .float("time", |t| t.is_finite(), "a number of seconds")?
                .map(|t| t as f32),
            alpha: l
                .float("alpha", |a| a > 0.0 && a < 1.0, "a number in (0, 1)")?
                .unwrap_or(0.01),
            block: l.int("block", 1, 4096, 8)? as u32,
            reference_spp: match l.raw("reference_spp") {
                None => None,
                Some(_) => Some(l.int("reference_spp", 1, 1 << 24, 1)? as u32),
            },
        });
    }
    // Checked once every value is: a missing reference is the usual state of a new case.
    if let Some(c) = out.iter().find(|c| !update && !c.reference.is_file()) {
        return Err(format!(
            "{}: case {:?}: reference {} does not exist (make it with vkrt test --update)",
            path.display(),
            c.name,
            c.reference.display()
        ));
    }
    Ok(Manifest {
        path: path.to_owned(),
        cases: out,
    })
}
