//! `vkrt cameras SCENE`: the glTF cameras a scene places, one `INDEX<TAB>NAME` line each, for
//! scripts that render every camera (`render --camera INDEX`, scripts/slurm/vkrt-slurm --frames).

use super::args::CamerasArgs;
use super::usage;
use vkrt::scene::load::{self, SceneOptions};

pub fn run(args: CamerasArgs) -> anyhow::Result<()> {
    let loaded = load_for_listing(&args)?;
    if loaded.scene.cameras.is_empty() {
        eprintln!(
            "vkrt: '{}' places no camera (vkrt render frames it automatically)",
            loaded.scene.name
        );
    }
    for (i, c) in loaded.scene.cameras.iter().enumerate() {
        println!("{i}\t{}", c.name);
    }
    Ok(())
}

/// The scene as `vkrt cameras` and `vkrt scene-info` read it: unlit (no default environment),
/// through its first camera, with the file's default materials.
pub fn load_for_listing(args: &CamerasArgs) -> anyhow::Result<load::LoadedScene> {
    let options = SceneOptions {
        scene: Some(&args.scene),
        camera: None,
        env: None,
        env_rotate_deg: 0.0,
        aspect: 1.0,
        lit: false,
        allow_outside_paths: args.allow_outside_paths,
        variant: None,
        time: None,
    };
    match load::load(&options) {
        Ok(loaded) => Ok(loaded),
        Err(e) if e.is_usage() => Err(usage(e.to_string())),
        Err(e) => Err(e.into()),
    }
}
