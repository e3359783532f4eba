//! `vkrt scene-info SCENE`: what a scene holds that the command line can choose or that decides
//! how it renders: its cameras (`--camera`), material variants (`--variant`), animations
//! (`--time` poses them), the glTF extensions it uses and whether vkrt reads them, and its
//! lights.
//! One `section: count` line per section, then one `INDEX<TAB>NAME` line per entry, so scripts
//! can read it as `vkrt cameras` is read.

use super::args::CamerasArgs;
use vkrt::scene::gltf::SUPPORTED_EXTENSIONS;
use vkrt::scene::{Environment, PunctualKind, Scene};

pub fn run(args: CamerasArgs) -> anyhow::Result<()> {
    let loaded = super::cameras::load_for_listing(&args)?;
    print!("{}", describe(&loaded.scene));
    Ok(())
}

fn section<'a>(out: &mut String, name: &str, entries: impl ExactSizeIterator<Item = &'a str>) {
    out.push_str(&format!("{name}: {}\n", entries.len()));
    for (i, e) in entries.enumerate() {
        out.push_str(&format!("{i}\t{e}\n"));
    }
}

/// The report `run` prints.
pub fn describe(scene: &Scene) -> String {
    let mut out = format!("scene: {}\n", scene.name);
    section(
        &mut out,
        "cameras",
        scene.cameras.iter().map(|c| c.name.as_str()),
    );
    section(
        &mut out,
        "variants",
        scene.variants.iter().map(String::as_str),
    );
    section(
        &mut out,
        "animations",
        scene.animations.iter().map(String::as_str),
    );
    let extensions: Vec<String> = (scene.extensions_used.iter())
        .map(|e| {
            let read = SUPPORTED_EXTENSIONS.contains(&e.as_str());
            format!("{e} ({})", if read { "read" } else { "ignored" })
        })
        .collect();
    section(
        &mut out,
        "extensions",
        extensions.iter().map(String::as_str),
    );
    let count =
        |f: &dyn Fn(&PunctualKind) -> bool| scene.lights.iter().filter(|l| f(&l.kind)).count();
    let emissive: usize = (scene.instances.iter())
        .flat_map(|i| &scene.meshes[i.mesh as usize].primitives)
        .filter(|p| scene.materials[p.material as usize].is_emissive())
        .map(|p| p.indices.len() / 3)
        .sum();
    let environment = match &scene.environment {
        Environment::None => "none".to_string(),
        Environment::Uniform(l) => format!("uniform {} {} {}", l.x, l.y, l.z),
        Environment::Map(m) => format!("map {}x{}", m.width, m.height),
    };
    out.push_str(&format!(
        "lights: {} point, {} spot, {} directional, {emissive} emissive triangles, environment {environment}\n",
        count(&|k| matches!(k, PunctualKind::Point)),
        count(&|k| matches!(k, PunctualKind::Spot { .. })),
        count(&|k| matches!(k, PunctualKind::Directional)),
    ));
    out
}
