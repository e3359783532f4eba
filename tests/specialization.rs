//! The path tracer specialized to a scene's features (src/render/scene_gpu/features.rs,
//! shaders_glsl/lib/features.glsl) renders what the general integrator renders, bit for bit: a
//! feature left off is code that would have done nothing. Two scenes between them use every
//! feature, and each feature is shown to change its scene's picture, so a detection that missed
//! one (or a constant that gated too much) could not pass.

use crate::common;
use std::sync::Arc;
use vkrt::render::{Backend, SceneFeatures, SceneGpu};
use vkrt::scene::environment::EnvironmentMap;
use vkrt::scene::gltf::{load, LoadOptions};
use vkrt::scene::{
    builtin, AlphaMode, Anisotropy, Clearcoat, DiffuseTransmission, Environment, Iridescence,
    PunctualKind, PunctualLight, Scene, Sheen, Volume,
};
use vkrt::session::{Progressive, RenderSettings};

const SIZE: u32 = 24;
const SPP: u32 = 4;

/// Beacon (textures, a normal map, tangents derived from its UVs) with a coat, sheen,
/// anisotropy and iridescence on its material, under an environment map and a point light.
fn layered_beacon() -> Scene {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/models/Beacon/Beacon.gltf"
    );
    let mut scene = load(path.as_ref(), &LoadOptions::default()).expect("Beacon");
    for m in &mut scene.materials {
        m.roughness = 0.4;
        m.clearcoat = Some(Clearcoat {
            factor: 0.8,
            roughness: 0.1,
            ..Clearcoat::default()
        });
        m.sheen = Some(Sheen {
            color: glam::Vec3::new(0.6, 0.3, 0.9),
            roughness: 0.5,
            ..Sheen::default()
        });
        m.anisotropy = Some(Anisotropy {
            strength: 0.9,
            rotation: 0.7,
            texture: None,
        });
        m.iridescence = Some(Iridescence {
            factor: 1.0,
            thickness_max: 600.0,
            ..Iridescence::default()
        });
    }
    // A sky brighter towards the zenith and warmer on one side, so where it is sampled matters.
    let (w, h) = (16u32, 8u32);
    let texels = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 / w as f32, (i / w) as f32 / h as f32);
            glam::Vec3::new(2.0 - 1.5 * y + x, 1.5 - y, 1.0 + 0.5 * x)
        })
        .collect();
    scene.environment = Environment::Map(EnvironmentMap {
        name: "gradient".into(),
        width: w,
        height: h,
        texels,
        rotation: 0.0,
    });
    // Above and beside the camera, about as bright at the model as the sky.
    let eye = scene.camera.transform.w_axis.truncate();
    let distance = eye.length().max(0.1);
    scene.lights.push(PunctualLight {
        name: "point".into(),
        kind: PunctualKind::Point,
        intensity: glam::Vec3::splat(2.0 * distance * distance),
        position: eye + distance * glam::Vec3::new(0.3, 0.5, 0.0),
        direction: -glam::Vec3::Y,
        range: None,
    });
    scene
}

/// The Cornell box with a cut-out (BLEND) red wall, a green wall of dispersive glass and white
/// walls that transmit diffusely, under a uniform sky that comes in through all of them. The
/// glass encloses an absorbing medium that never ends (the wall is one quad), so with the
/// volume the sky seen through it is black.
fn cut_out_and_glass_box() -> Scene {
    let mut scene = builtin::cornell_box();
    scene.environment = Environment::Uniform(glam::Vec3::splat(0.5));
    scene.materials[0].diffuse_transmission = Some(DiffuseTransmission {
        factor: 0.5,
        color: glam::Vec3::new(0.9, 0.6, 0.3),
        ..DiffuseTransmission::default()
    });
    scene.materials[1].base_color.w = 0.5;
    scene.materials[1].alpha_mode = AlphaMode::Blend;
    let green = &mut scene.materials[2];
    green.transmission = 1.0;
    green.roughness = 0.2;
    green.volume = Some(Volume {
        attenuation_color: glam::Vec3::new(0.2, 0.9, 0.4),
        attenuation_distance: 0.3,
        ..Volume::default()
    });
    // It reflects (Material::diffuse has no specular): what it reflects is where the dispersive
    // path's channel shows, since nothing comes back out of the medium.
    green.specular = 1.0;
    green.dispersion = 1.0;
    scene
}

fn render(
    ctx: &Arc<vkrt::gpu::Context>,
    scene: &Scene,
    backend: Backend,
    features: Option<SceneFeatures>,
) -> Vec<f32> {
    let mut gpu = SceneGpu::upload(ctx, scene).expect("upload");
    if let Some(f) = features {
        gpu.features = f;
    }
    let settings = RenderSettings {
        backend,
        ..common::settings(SIZE, SIZE, 6, 3)
    };
    let mut tracer = Progressive::new(ctx, Arc::new(gpu), &scene.camera, settings).expect("tracer");
    tracer.render(SPP, |_| {}).expect("render");
    tracer.read_image().expect("read")
}

/// Which pixels differ, and by how much at most.
fn difference(a: &[f32], b: &[f32]) -> (usize, f32) {
    let differ = a.chunks(4).zip(b.chunks(4)).filter(|(x, y)| x != y).count();
    let most = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max);
    (differ, most)
}

#[test]
fn each_scene_uses_the_features_it_was_given() {
    let Some(gpu) = common::gpu("each_scene_uses_the_features_it_was_given") else {
        return;
    };
    let features = |s: &Scene| SceneGpu::upload(&gpu.ctx, s).expect("upload").features;
    assert_eq!(features(&builtin::cornell_box()).to_string(), "none");
    assert_eq!(
        features(&layered_beacon()).to_string(),
        "textures, normal maps, clearcoat, sheen, anisotropy, environment map, punctual lights, iridescence"
    );
    assert_eq!(
        features(&cut_out_and_glass_box()).to_string(),
        "alpha, transmission, volumes, diffuse transmission, dispersion"
    );
}

#[test]
fn the_specialized_path_tracer_renders_what_the_general_one_does() {
    let Some(gpu) = common::gpu("the_specialized_path_tracer_renders_what_the_general_one_does")
    else {
        return;
    };
    let ctx = &gpu.ctx;
    let mut backends = vec![Backend::Query];
    if ctx.rt_pipeline.is_some() {
        backends.push(Backend::Pipeline);
    }
    for backend in backends {
        for scene in [
            builtin::cornell_box(),
            layered_beacon(),
            cut_out_and_glass_box(),
        ] {
            let specialized = render(ctx, &scene, backend, None);
            let general = render(ctx, &scene, backend, Some(SceneFeatures::ALL));
            let (differ, most) = difference(&specialized, &general);
            assert_eq!(
                differ, 0,
                "{backend:?}, {}: {differ} pixels differ (by up to {most}) between the pipeline specialized to {} and the general one",
                scene.name,
                SceneGpu::upload(ctx, &scene).expect("upload").features,
            );
        }
    }
}

/// Each feature's data, taken out of its scene, changes the picture: so the scenes above would
/// show a pipeline specialized without it (whose code then reads as if the data were absent).
#[test]
fn every_feature_changes_its_scenes_picture() {
    let Some(gpu) = common::gpu("every_feature_changes_its_scenes_picture") else {
        return;
    };
    let ctx = &gpu.ctx;
    type Case = (&'static str, fn() -> Scene, fn(&mut Scene));
    let cases: [Case; 13] = [
        // Every texture: the normal map is one too.
        ("textures", layered_beacon, |s| {
            for m in &mut s.materials {
                m.base_color_texture = None;
                m.metallic_roughness_texture = None;
                m.emissive_texture = None;
                m.normal_texture = None;
            }
        }),
        ("normal maps", layered_beacon, |s| {
            s.materials.iter_mut().for_each(|m| m.normal_texture = None)
        }),
        ("clearcoat", layered_beacon, |s| {
            s.materials.iter_mut().for_each(|m| m.clearcoat = None)
        }),
        ("sheen", layered_beacon, |s| {
            s.materials.iter_mut().for_each(|m| m.sheen = None)
        }),
        ("anisotropy", layered_beacon, |s| {
            s.materials.iter_mut().for_each(|m| m.anisotropy = None)
        }),
        ("iridescence", layered_beacon, |s| {
            s.materials.iter_mut().for_each(|m| m.iridescence = None)
        }),
        ("environment map", layered_beacon, |s| {
            s.environment = Environment::Uniform(glam::Vec3::splat(1.5))
        }),
        ("punctual lights", layered_beacon, |s| s.lights.clear()),
        ("alpha", cut_out_and_glass_box, |s| {
            s.materials
                .iter_mut()
                .for_each(|m| m.alpha_mode = AlphaMode::Opaque)
        }),
        ("transmission", cut_out_and_glass_box, |s| {
            s.materials.iter_mut().for_each(|m| m.transmission = 0.0)
        }),
        ("volumes", cut_out_and_glass_box, |s| {
            s.materials.iter_mut().for_each(|m| m.volume = None)
        }),
        ("diffuse transmission", cut_out_and_glass_box, |s| {
            s.materials
                .iter_mut()
                .for_each(|m| m.diffuse_transmission = None)
        }),
        ("dispersion", cut_out_and_glass_box, |s| {
            s.materials.iter_mut().for_each(|m| m.dispersion = 0.0)
        }),
    ];
    let mut reference: Vec<(String, Vec<f32>)> = Vec::new();
    for (feature, make, strip) in cases {
        let scene = make();
        let whole = match reference.iter().find(|(name, _)| *name == scene.name) {
            Some((_, image)) => image.clone(),
            None => {
                let image = render(ctx, &scene, Backend::Query, Some(SceneFeatures::ALL));
                reference.push((scene.name.clone(), image.clone()));
                image
            }
        };
        let mut stripped = scene.clone();
        strip(&mut stripped);
        let without = SceneGpu::upload(ctx, &stripped).expect("upload").features;
        assert!(
            !without.to_string().split(", ").any(|f| f == feature),
            "{feature}: still on after it was taken out ({without})"
        );
        let image = render(ctx, &stripped, Backend::Query, Some(SceneFeatures::ALL));
        let (differ, _) = difference(&whole, &image);
        assert!(
            differ >= (SIZE * SIZE / 20) as usize,
            "{feature}: only {differ} of {} pixels change without it: {} does not exercise it",
            SIZE * SIZE,
            scene.name
        );
    }
}
