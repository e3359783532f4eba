//! `vkrt export`: a scene for another renderer (scene/export.rs), lit as `vkrt render` lights it.

use super::args::ExportArgs;
use super::{check_image, load_scene, usage};
use vkrt::scene::export::{self, ExportError};

pub fn run(args: ExportArgs) -> anyhow::Result<()> {
    check_image(args.width, args.height, 1)?;
    let scene = load_scene(&args.scene, args.width as f32 / args.height as f32, true)?;
    match export::write(&scene, args.width, args.height, &args.out) {
        Ok(()) => {
            println!("wrote scene '{}' to {}", scene.name, args.out.display());
            Ok(())
        }
        // The scene cannot be written for the other renderer: the input is the problem.
        Err(e @ ExportError::Unsupported { .. }) => Err(usage(e.to_string())),
        Err(e) => Err(e.into()),
    }
}
