//! Which scene a front end shows and how it is lit: a built-in scene or a glTF file, the glTF
//! camera to look through, the environment light (`--env R,G,B|FILE`) and the default-environment
//! rule. `vkrt render`, `vkrt bench` and the viewer all load through [`load`], so a file is lit
//! the same way whichever of them opens it.
//!
//! The options are the command line's scene options (`[SCENE] --camera --env --env-rotate`), and
//! the errors name them: the viewer passes a scene alone, so only a missing or broken file can
//! fail there.

use super::environment::{EnvironmentError, EnvironmentMap};
use super::gltf::{self, CameraChoice, GltfError};
use super::{builtin, Environment, Scene};
use glam::Vec3;
use std::path::Path;

/// What to load and how to light it.
#[derive(Clone, Copy, Debug)]
pub struct SceneOptions<'a> {
    /// A built-in scene name or a glTF 2.0 file (.gltf or .glb); the Cornell box when `None`.
    pub scene: Option<&'a str>,
    /// `--camera`: a glTF camera by name or index (see [`camera_choice`]); only for files.
    pub camera: Option<&'a str>,
    /// `--env`: replaces the scene's own environment (see [`parse_environment`]).
    pub env: Option<&'a str>,
    /// `--env-rotate`: degrees about +Y for an `env` map.
    pub env_rotate_deg: f32,
    /// Image width / height, for framing a file that has no camera.
    pub aspect: f32,
    /// Whether the render uses the scene's lights. AO does not, so it gets no default
    /// environment (which would only cost an upload).
    pub lit: bool,
    /// `--allow-outside-paths`: see [`gltf::LoadOptions::allow_outside_paths`].
    pub allow_outside_paths: bool,
    /// `--variant`: a KHR_materials_variants variant by name; only for files.
    pub variant: Option<&'a str>,
    /// `--time`: the file's animations at this many seconds; only for files.
    pub time: Option<f32>,
}

impl<'a> SceneOptions<'a> {
    /// `scene` lit as it comes (or by the default environment), through its own camera.
    pub fn new(scene: Option<&'a str>, aspect: f32) -> SceneOptions<'a> {
        SceneOptions {
            scene,
            camera: None,
            env: None,
            env_rotate_deg: 0.0,
            aspect,
            lit: true,
            allow_outside_paths: false,
            variant: None,
            time: None,
        }
    }
}

/// A loaded scene, with the reason it was given the default environment, if it was: front ends
/// that can say so warn with it.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub scene: Scene,
    /// [`Scene::default_environment_reason`] when a uniform environment of 1 was added.
    pub default_environment: Option<&'static str>,
}

/// Why `--env` does not name an environment.
#[derive(Debug, thiserror::Error)]
pub enum EnvSpecError {
    #[error("--env {0}: give R,G,B or a single number")]
    Components(String),
    #[error("--env {0}: radiance must be finite and not negative")]
    Radiance(String),
    #[error("--env {0}: no such file (and not R,G,B)")]
    NoSuchFile(String),
    /// The map exists but cannot be read.
    #[error(transparent)]
    Map(#[from] EnvironmentError),
}

#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error("--env-rotate must be a finite number of degrees")]
    EnvRotateNotFinite,
    #[error("{0}: no such file or built-in scene (built-in: {names})", names = builtin::NAMES.join(", "))]
    NoSuchScene(String),
    #[error("--camera chooses among a glTF file's cameras; built-in scenes have one")]
    CameraOnBuiltin,
    #[error("--time samples a glTF file's animations; built-in scenes have none")]
    TimeOnBuiltin,
    #[error("--variant chooses among a glTF file's material variants; built-in scenes have none")]
    VariantOnBuiltin,
    #[error("--env-rotate needs --env FILE")]
    EnvRotateWithoutEnv,
    #[error(transparent)]
    Env(#[from] EnvSpecError),
    /// The file exists but does not load (this includes a `--camera` it does not have).
    #[error(transparent)]
    Gltf(#[from] GltfError),
}

impl LoadError {
    /// True for a mistake in the options themselves (the command line's exit 2), false for a
    /// file that exists but cannot be read.
    pub fn is_usage(&self) -> bool {
        !matches!(
            self,
            LoadError::Gltf(_) | LoadError::Env(EnvSpecError::Map(_))
        )
    }
}

/// `--camera`: a number is an index into the file's cameras, anything else a name.
pub fn camera_choice(text: &str) -> CameraChoice {
    match text.parse::<usize>() {
        Ok(i) => CameraChoice::Index(i),
        Err(_) => CameraChoice::Name(text.to_string()),
    }
}

/// `--env R,G,B` (or a single number) as a uniform radiance, anything else as an
/// equirectangular `.exr`/`.hdr` map turned by `rotate_deg` about +Y.
pub fn parse_environment(value: &str, rotate_deg: f32) -> Result<Environment, EnvSpecError> {
    let numbers: Result<Vec<f32>, _> = value.split(',').map(|v| v.trim().parse::<f32>()).collect();
    if let Ok(n) = numbers {
        let rgb = match n[..] {
            [v] => Vec3::splat(v),
            [r, g, b] => Vec3::new(r, g, b),
            _ => return Err(EnvSpecError::Components(value.to_string())),
        };
        if !rgb.is_finite() || rgb.min_element() < 0.0 {
            return Err(EnvSpecError::Radiance(value.to_string()));
        }
        return Ok(Environment::Uniform(rgb));
    }
    let path = Path::new(value);
    if !path.exists() {
        return Err(EnvSpecError::NoSuchFile(value.to_string()));
    }
    let mut map = EnvironmentMap::load(path)?;
    map.rotation = rotate_deg.to_radians();
    Ok(Environment::Map(map))
}

/// Loads `options.scene` and lights it: `--env` when given, else the scene's own lights, else
/// (for a lit render) the default environment of [`Scene::default_environment_reason`].
pub fn load(options: &SceneOptions) -> Result<LoadedScene, LoadError> {
    if !options.env_rotate_deg.is_finite() {
        return Err(LoadError::EnvRotateNotFinite);
    }
    let mut from_file = false;
    let mut scene = match options.scene {
        None => builtin::cornell_box(),
        Some(name) => match builtin::by_name(name) {
            Some(scene) => scene,
            None if Path::new(name).exists() => {
                from_file = true;
                let camera = options.camera.map(camera_choice);
                gltf::load(
                    Path::new(name),
                    &gltf::LoadOptions {
                        camera,
                        aspect: options.aspect,
                        allow_outside_paths: options.allow_outside_paths,
                        variant: options.variant.map(str::to_string),
                        time: options.time,
                    },
                )?
            }
            None => return Err(LoadError::NoSuchScene(name.to_string())),
        },
    };
    if options.camera.is_some() && !from_file {
        return Err(LoadError::CameraOnBuiltin);
    }
    if options.variant.is_some() && !from_file {
        return Err(LoadError::VariantOnBuiltin);
    }
    if options.time.is_some() && !from_file {
        return Err(LoadError::TimeOnBuiltin);
    }
    if let Some(env) = options.env {
        scene.environment = parse_environment(env, options.env_rotate_deg)?;
    } else if options.env_rotate_deg != 0.0 {
        return Err(LoadError::EnvRotateWithoutEnv);
    }
    let mut default_environment = None;
    if let Some(reason) = scene.default_environment_reason(from_file && options.env.is_none()) {
        if options.lit {
            scene.environment = Environment::Uniform(Vec3::ONE);
            default_environment = Some(reason);
        }
    }
    Ok(LoadedScene {
        scene,
        default_environment,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options(scene: Option<&str>) -> SceneOptions<'_> {
        SceneOptions::new(scene, 1.0)
    }

    #[test]
    fn no_scene_is_the_cornell_box_lit_by_its_own_light() {
        let loaded = load(&options(None)).unwrap();
        assert_eq!(loaded.scene.name, builtin::cornell_box().name);
        assert_eq!(loaded.default_environment, None);
    }

    /// The viewer once skipped the default-environment rule for built-in scenes; sharing `load`
    /// changes nothing only while none of them needs it.
    #[test]
    fn no_built_in_scene_needs_the_default_environment() {
        for name in builtin::NAMES {
            let loaded = load(&options(Some(name))).unwrap();
            assert_eq!(loaded.default_environment, None, "{name}");
        }
    }

    #[test]
    fn environments_parse_as_radiance_or_a_file() {
        assert!(matches!(
            parse_environment("0.5", 0.0),
            Ok(Environment::Uniform(c)) if c == Vec3::splat(0.5)
        ));
        assert!(matches!(
            parse_environment("1, 2,3", 0.0),
            Ok(Environment::Uniform(c)) if c == Vec3::new(1.0, 2.0, 3.0)
        ));
        let err = |v: &str| parse_environment(v, 0.0).unwrap_err().to_string();
        assert_eq!(err("1,2"), "--env 1,2: give R,G,B or a single number");
        assert_eq!(
            err("-1"),
            "--env -1: radiance must be finite and not negative"
        );
        assert_eq!(
            err("inf"),
            "--env inf: radiance must be finite and not negative"
        );
        assert_eq!(
            err("nosuch.exr"),
            "--env nosuch.exr: no such file (and not R,G,B)"
        );
    }

    #[test]
    fn option_mistakes_are_usage_errors() {
        let fails = |o: SceneOptions| load(&o).unwrap_err();
        let e = fails(options(Some("no-such-scene")));
        assert!(e.is_usage());
        assert_eq!(
            e.to_string(),
            format!(
                "no-such-scene: no such file or built-in scene (built-in: {})",
                builtin::NAMES.join(", ")
            )
        );
        let camera = SceneOptions {
            camera: Some("0"),
            ..options(None)
        };
        assert!(matches!(fails(camera), LoadError::CameraOnBuiltin));
        let rotate = SceneOptions {
            env_rotate_deg: 30.0,
            ..options(None)
        };
        assert!(matches!(fails(rotate), LoadError::EnvRotateWithoutEnv));
        let rotate = SceneOptions {
            env_rotate_deg: f32::NAN,
            ..options(None)
        };
        assert!(matches!(fails(rotate), LoadError::EnvRotateNotFinite));
        let env = SceneOptions {
            env: Some("1,2"),
            ..options(None)
        };
        assert!(fails(env).is_usage());
    }

    #[test]
    fn unreadable_files_are_not_usage_errors() {
        let dir = std::env::temp_dir().join(format!("vkrt-scene-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("broken.gltf");
        std::fs::write(&bad, b"{ not json").unwrap();
        let e = load(&options(bad.to_str())).unwrap_err();
        assert!(!e.is_usage());
        assert!(e.to_string().contains("broken.gltf"), "{e}");
        let map = dir.join("broken.hdr");
        std::fs::write(&map, b"not a map").unwrap();
        let env = SceneOptions {
            env: map.to_str(),
            ..options(None)
        };
        assert!(!load(&env).unwrap_err().is_usage());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn numbers_choose_cameras_by_index() {
        assert!(matches!(camera_choice("2"), CameraChoice::Index(2)));
        assert!(matches!(camera_choice("top"), CameraChoice::Name(n) if n == "top"));
    }
}
