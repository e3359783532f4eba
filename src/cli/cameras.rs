//! `vkrt cameras SCENE`: the glTF cameras a scene places, one `INDEX<TAB>NAME` line each, for
//! scripts that render every camera (`render --camera INDEX`, scripts/slurm/vkrt-slurm --frames).

use super::args::CamerasArgs;
use super::usage;
use vkrt::scene::load::{self, SceneOptions};

pub fn run(args: CamerasArgs) -> anyhow::Result<()> {
    let options = SceneOptions {
        scene: Some(&args.scene),
        camera: None,
        env: Some("0"),
        env_rotate_deg: 0.0,
        aspect: 1.0,
        lit: false,
        allow_outside_paths: args.allow_outside_paths,
        variant: None,
    };
    let loaded = match load::load(&options) {
        Ok(loaded) => loaded,
        Err(e) if e.is_usage() => return Err(usage(e.to_string())),
        Err(e) => return Err(e.into()),
    };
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
