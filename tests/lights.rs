//! Punctual lights, the environment, alpha coverage, emissive textures, orthographic cameras and
//! the normal transform, each against a closed form (or an exact quadrature) on lavapipe.

use crate::common;

use common::{assert_converges_to, gpu, render, settings};
use glam::{Mat4, Vec2, Vec3};
use std::f64::consts::PI;
use vkrt::scene::environment::{uv_to_direction, EnvironmentMap};
use vkrt::scene::{
    builtin, AlphaMode, Camera, Environment, Filter, Image, Instance, Material, Mesh, Primitive,
    Projection, PunctualKind, PunctualLight, Sampler, Scene, Texture, TextureRef, Wrap,
};

/// 4.5 standard errors: a false failure about once in 150,000 checks per channel.
const Z: f64 = 4.5;
const ALBEDO: f32 = 0.8;

/// A square in the plane y = `y` (half side `half`), facing up or down, with UVs 0..1 across
/// x and z.
fn square(half: f32, y: f32, up: bool, material: u32) -> Primitive {
    let positions = vec![
        Vec3::new(-half, y, -half),
        Vec3::new(half, y, -half),
        Vec3::new(half, y, half),
        Vec3::new(-half, y, half),
    ];
    let uv0 = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(0.0, 1.0),
    ];
    // Seen from +Y, 0 -> 3 -> 2 is counter-clockwise.
    let indices = if up {
        vec![0, 3, 2, 0, 2, 1]
    } else {
        vec![0, 1, 2, 0, 2, 3]
    };
    Primitive {
        positions,
        uv0,
        indices,
        material,
        ..Primitive::default()
    }
}

/// A 20 m diffuse floor seen straight down through a 0.5 degree camera at height `eye`: every
/// pixel sees the floor within a few millimetres of the origin.
fn floor_scene(eye: f32) -> Scene {
    let floor = Mesh::single("floor", square(10.0, 0.0, true, 0));
    Scene::new(
        "floor",
        vec![floor],
        vec![Material::diffuse("floor", Vec3::splat(ALBEDO))],
        vec![Instance {
            mesh: 0,
            transform: Mat4::IDENTITY,
        }],
        Camera::look_at(Vec3::new(0.0, eye, 0.0), Vec3::ZERO, 0.5f32.to_radians()),
    )
}

fn add_mesh(scene: &mut Scene, mesh: Mesh, material: Material) {
    let m = scene.materials.len() as u32;
    let mut mesh = mesh;
    for p in &mut mesh.primitives {
        p.material = m;
    }
    scene.materials.push(material);
    scene.meshes.push(mesh);
    scene.instances.push(Instance {
        mesh: scene.meshes.len() as u32 - 1,
        transform: Mat4::IDENTITY,
    });
}

/// A texture of `w` x `h` RGBA8 texels, sampled nearest with clamping.
fn add_texture(scene: &mut Scene, w: u32, h: u32, pixels: Vec<u8>) -> TextureRef {
    scene.images.push(Image {
        name: "test".into(),
        width: w,
        height: h,
        pixels,
    });
    scene.samplers.push(Sampler {
        mag_filter: Filter::Nearest,
        min_filter: Filter::Nearest,
        mipmap_filter: None,
        wrap_s: Wrap::ClampToEdge,
        wrap_t: Wrap::ClampToEdge,
    });
    scene.textures.push(Texture {
        name: "test".into(),
        image: scene.images.len() as u32 - 1,
        sampler: scene.samplers.len() as u32 - 1,
    });
    TextureRef::new(scene.textures.len() as u32 - 1)
}

/// UVs on the lit plane's light that put its x < 0 half on texel 0 and the other on texel 1 of
/// a 2x1 texture.
fn split_light_uvs(scene: &mut Scene) {
    let light = &mut scene.meshes[1].primitives[0];
    light.uv0 = light
        .positions
        .iter()
        .map(|p| Vec2::new(if p.x < 0.0 { 0.0 } else { 1.0 }, 0.0))
        .collect();
}

fn point(position: Vec3, intensity: f32) -> PunctualLight {
    PunctualLight {
        name: "point".into(),
        kind: PunctualKind::Point,
        intensity: Vec3::splat(intensity),
        position,
        direction: -Vec3::Y,
        range: None,
    }
}

fn lambert(e: f64) -> f64 {
    ALBEDO as f64 / PI * e
}

#[test]
fn punctual_lights_match_the_inverse_square_law_and_cones() {
    let Some(gpu) = gpu("punctual_lights_match_the_inverse_square_law_and_cones") else {
        return;
    };
    let h = 1.5f32;
    let run = |lights: Vec<PunctualLight>| {
        let mut scene = floor_scene(0.5);
        scene.lights = lights;
        render(&gpu.ctx, &scene, settings(16, 16, 1, 5), 4)
    };
    // Point: E = I / h^2 straight below.
    let rgba = run(vec![point(Vec3::new(0.0, h, 0.0), 9.0)]);
    let e = 9.0 / (h as f64 * h as f64);
    assert_converges_to(&rgba, [lambert(e); 3], Z, "point light");

    // Range window: (1 - (d / range)^4) at d = h, range = 2h.
    let mut ranged = point(Vec3::new(0.0, h, 0.0), 9.0);
    ranged.range = Some(2.0 * h);
    let rgba = run(vec![ranged]);
    assert_converges_to(
        &rgba,
        [lambert(e * (1.0 - 1.0 / 16.0)); 3],
        Z,
        "point light with range",
    );

    // Spot 20/30 degrees, its axis tilted 25 degrees away from the floor point: glTF's smooth
    // falloff ((cos 25 - cos 30) / (cos 20 - cos 30))^2. Outside the outer cone: nothing.
    let spot = |tilt_deg: f32| {
        let t = tilt_deg.to_radians();
        PunctualLight {
            kind: PunctualKind::Spot {
                inner_cone: 20f32.to_radians(),
                outer_cone: 30f32.to_radians(),
            },
            direction: Vec3::new(t.sin(), -t.cos(), 0.0),
            ..point(Vec3::new(0.0, h, 0.0), 9.0)
        }
    };
    let c = |d: f64| d.to_radians().cos();
    let falloff = ((c(25.0) - c(30.0)) / (c(20.0) - c(30.0))).powi(2);
    let rgba = run(vec![spot(25.0)]);
    assert_converges_to(
        &rgba,
        [lambert(e * falloff); 3],
        Z,
        "spot light in the falloff",
    );
    let rgba = run(vec![spot(10.0)]);
    assert_converges_to(
        &rgba,
        [lambert(e); 3],
        Z,
        "spot light inside the inner cone",
    );
    let rgba = run(vec![spot(35.0)]);
    assert_converges_to(&rgba, [0.0; 3], Z, "spot light outside the outer cone");

    // Directional, 60 degrees from the vertical: E cos 60.
    let t = 60f32.to_radians();
    let sun = PunctualLight {
        kind: PunctualKind::Directional,
        direction: Vec3::new(t.sin(), -t.cos(), 0.0),
        ..point(Vec3::ZERO, 3.0)
    };
    let rgba = run(vec![sun]);
    assert_converges_to(&rgba, [lambert(3.0 * 0.5); 3], Z, "directional light");
}

#[test]
fn punctual_and_area_lights_share_one_selection_distribution() {
    let Some(gpu) = gpu("punctual_and_area_lights_share_one_selection_distribution") else {
        return;
    };
    // The lit plane's square light plus a point light: selection by power sends some samples to
    // each, and the pmf must appear in both strategies' pdfs for the sum to come out right.
    let (half, height, radiance) = (0.3f32, 1.0f32, 4.0f32);
    let mut scene = builtin::lit_plane(half, height, radiance, ALBEDO, true);
    // Off to the side, so the (one-sided, opaque) square does not hide it.
    let p = Vec3::new(1.5, 1.0, 0.0);
    scene.lights = vec![point(p, 2.0)];
    // 256 samples: at 32 the mean could not tell a 2% bias (common::assert_converges_to).
    let rgba = render(&gpu.ctx, &scene, settings(32, 32, 1, 9), 256);
    let d2 = p.length_squared() as f64;
    let e_point = 2.0 * (p.y as f64 / d2.sqrt()) / d2;
    let e = builtin::square_light_irradiance(half, height, radiance) as f64 + e_point;
    assert_converges_to(&rgba, [lambert(e); 3], Z, "square light + point light");
}

#[test]
fn uniform_environment_lights_a_convex_object_with_its_albedo() {
    let Some(gpu) = gpu("uniform_environment_lights_a_convex_object_with_its_albedo") else {
        return;
    };
    // A convex, flat-shaded sphere under a uniform sky: every bounce escapes, so Lo = albedo L
    // exactly, at any depth. The camera is close enough that the sphere fills the view.
    let mut ball = builtin::sphere(2, 0);
    ball.normals.clear();
    let mut scene = Scene::new(
        "ball",
        vec![Mesh::single("ball", ball)],
        vec![Material::diffuse("ball", Vec3::new(0.2, 0.5, 0.8))],
        vec![Instance {
            mesh: 0,
            transform: Mat4::IDENTITY,
        }],
        Camera::look_at(Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO, 10f32.to_radians()),
    );
    scene.environment = Environment::Uniform(Vec3::splat(2.0));
    let rgba = render(&gpu.ctx, &scene, settings(16, 16, 4, 2), 64);
    assert_converges_to(&rgba, [0.4, 1.0, 1.6], Z, "sphere in a uniform environment");
}

/// A small equirectangular map with a bright "sun" texel, a sky gradient and a dark ground.
fn test_map(rotation: f32) -> EnvironmentMap {
    let (w, h) = (16u32, 8u32);
    let mut texels = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let sky = Vec3::new(0.2, 0.3, 0.6) * (1.0 + x as f32 / w as f32);
            texels.push(if (x, y) == (5, 2) {
                Vec3::new(200.0, 180.0, 150.0)
            } else if y >= h / 2 {
                Vec3::splat(0.05)
            } else {
                sky
            });
        }
    }
    EnvironmentMap {
        name: "test".into(),
        width: w,
        height: h,
        texels,
        rotation,
    }
}

/// Irradiance on a plane with normal n from the map (filtered bilinearly, as the shader reads
/// it): the integral of L max(0, n.w) over the sphere, by midpoint quadrature with 32x32 points
/// per texel (the filter bends only on lines through texel centres, which are step edges).
fn irradiance(map: &EnvironmentMap, n: Vec3) -> [f64; 3] {
    const SUB: u32 = 32;
    let env = Environment::Map(map.clone());
    let mut e = [0.0f64; 3];
    let (du, dv) = (1.0 / map.width as f64, 1.0 / map.height as f64);
    for y in 0..map.height * SUB {
        for x in 0..map.width * SUB {
            let u = (x as f64 + 0.5) * du / SUB as f64;
            let v = (y as f64 + 0.5) * dv / SUB as f64;
            let d = uv_to_direction(u as f32, v as f32, map.rotation);
            let cos = n.dot(d) as f64;
            if cos <= 0.0 {
                continue;
            }
            // d(omega) = sin(theta) dtheta dphi = 2 pi^2 sin(pi v) du dv.
            let w = 2.0 * PI * PI * (PI * v).sin() * du * dv / (SUB * SUB) as f64;
            let l = env.radiance(d);
            for c in 0..3 {
                e[c] += l[c] as f64 * cos * w;
            }
        }
    }
    e
}

#[test]
fn environment_map_importance_sampling_is_unbiased() {
    let Some(gpu) = gpu("environment_map_importance_sampling_is_unbiased") else {
        return;
    };
    // A wall facing +X (it hides the -X half of the sky), seen head-on; rotating the map moves
    // the sun and changes the answer, so the rotation is tested too.
    for rotation_deg in [0.0f32, 90.0] {
        let map = test_map(rotation_deg.to_radians());
        let wall = Mesh::single("wall", square(10.0, 0.0, true, 0));
        let mut scene = Scene::new(
            "wall",
            vec![wall],
            vec![Material::diffuse("wall", Vec3::splat(ALBEDO))],
            vec![Instance {
                mesh: 0,
                // y-up square turned to face +X.
                transform: Mat4::from_rotation_z(-std::f32::consts::FRAC_PI_2),
            }],
            Camera::look_at(Vec3::new(0.5, 0.0, 0.0), Vec3::ZERO, 0.5f32.to_radians()),
        );
        let e = irradiance(&map, Vec3::X);
        scene.environment = Environment::Map(map);
        let rgba = render(&gpu.ctx, &scene, settings(32, 32, 1, 4), 64);
        assert_converges_to(
            &rgba,
            e.map(lambert),
            Z,
            &format!("wall under an environment map rotated {rotation_deg} degrees"),
        );
    }
}

#[test]
fn alpha_mask_and_blend_let_every_kind_of_ray_through() {
    let Some(gpu) = gpu("alpha_mask_and_blend_let_every_kind_of_ray_through") else {
        return;
    };
    let (half, height, radiance) = (0.2f32, 1.0f32, 10.0f32);
    let e = builtin::square_light_irradiance(half, height, radiance) as f64;
    // An occluder between the floor and the light (y = 0.75), above the camera (y = 0.5).
    let with_occluder = |alpha: f32, mode: AlphaMode, texture: bool| {
        let mut scene = builtin::lit_plane(half, height, radiance, ALBEDO, true);
        let mut m = Material {
            alpha_mode: mode,
            ..Material::diffuse("occluder", Vec3::splat(0.5))
        };
        m.base_color.w = alpha;
        if texture {
            // Left texel (u < 0.5, x < 0) a hole, right texel solid.
            m.base_color_texture = Some(add_texture(
                &mut scene,
                2,
                1,
                vec![255, 255, 255, 0, 255, 255, 255, 255],
            ));
        }
        add_mesh(
            &mut scene,
            Mesh::single("occluder", square(2.0, 0.75, false, 0)),
            m,
        );
        scene
    };
    let mask = AlphaMode::Mask { cutoff: 0.5 };
    let cases = [
        (0.2, mask, false, e, "masked-out occluder"),
        (0.8, mask, false, 0.0, "masked-in occluder"),
        (1.0, AlphaMode::Opaque, false, 0.0, "opaque occluder"),
        (
            1.0,
            mask,
            true,
            0.5 * e,
            "half-cut occluder (texture alpha)",
        ),
        (
            0.3,
            AlphaMode::Blend,
            false,
            0.7 * e,
            "blended occluder (coverage 0.3)",
        ),
    ];
    for (alpha, mode, texture, want, what) in cases {
        let scene = with_occluder(alpha, mode, texture);
        // 128 samples: the half-cut occluder's mean could not tell a 2% bias at 32.
        let rgba = render(&gpu.ctx, &scene, settings(32, 32, 1, 6), 128);
        assert_converges_to(&rgba, [lambert(want); 3], Z, what);
    }
    // Camera rays: from above the occluder, a masked-out one must show the floor as if absent.
    let mut scene = with_occluder(0.2, mask, false);
    scene.camera = Camera::look_at(Vec3::new(0.0, 0.9, 0.0), Vec3::ZERO, 0.5f32.to_radians());
    let rgba = render(&gpu.ctx, &scene, settings(32, 32, 1, 6), 32);
    assert_converges_to(
        &rgba,
        [lambert(e); 3],
        Z,
        "camera through a masked-out occluder",
    );
}

#[test]
fn emissive_textures_light_what_they_show() {
    let Some(gpu) = gpu("emissive_textures_light_what_they_show") else {
        return;
    };
    // The lit plane's light with an emissive texture black on one half: by symmetry the floor
    // point below the centre gets half the irradiance. The light set weights triangles by their
    // texture, and both strategies must read the same texels.
    let (half, height, radiance) = (0.3f32, 1.0f32, 6.0f32);
    let mut scene = builtin::lit_plane(half, height, radiance, ALBEDO, true);
    let tex = add_texture(&mut scene, 2, 1, vec![0, 0, 0, 255, 255, 255, 255, 255]);
    split_light_uvs(&mut scene);
    scene.materials[1].emissive_texture = Some(tex);
    let rgba = render(&gpu.ctx, &scene, settings(32, 32, 1, 8), 64);
    let e = builtin::square_light_irradiance(half, height, radiance) as f64;
    assert_converges_to(
        &rgba,
        [lambert(0.5 * e); 3],
        Z,
        "half-black emissive texture",
    );
}

#[test]
fn orthographic_camera_sees_ymag_each_way() {
    let Some(gpu) = gpu("orthographic_camera_sees_ymag_each_way") else {
        return;
    };
    // An emitting square of side 1 under an orthographic camera with ymag 1 (a 2 x 2 m view):
    // a quarter of the image is the light, whatever the distance.
    let light = Mesh::single("light", square(0.5, 0.0, true, 0));
    let mut scene = Scene::new(
        "ortho",
        vec![light],
        vec![Material::emitter("light", Vec3::ZERO, Vec3::ONE)],
        vec![Instance {
            mesh: 0,
            transform: Mat4::IDENTITY,
        }],
        Camera::look_at(Vec3::new(0.0, 3.0, 0.0), Vec3::ZERO, 1.0),
    );
    scene.camera.projection = Projection::Orthographic { ymag: 1.0 };
    let rgba = render(&gpu.ctx, &scene, settings(64, 64, 0, 1), 1);
    let lit = rgba.chunks_exact(4).filter(|p| p[0] > 0.5).count();
    assert_eq!(lit, 32 * 32, "lit pixels of a 64x64 orthographic view");
}

#[test]
fn normals_transform_by_the_inverse_transpose() {
    let Some(gpu) = gpu("normals_transform_by_the_inverse_transpose") else {
        return;
    };
    // A floor with vertex normals +Y under rotate-then-stretch: M = S(1, 3, 1) R_z(30 deg). Its
    // true normal is M^-T n; M n would be 56 degrees off. A directional light along the true
    // normal gives albedo / pi x E only if the shading normal is right.
    let m = Mat4::from_scale(Vec3::new(1.0, 3.0, 1.0)) * Mat4::from_rotation_z(30f32.to_radians());
    let normal = (m.inverse().transpose().transform_vector3(Vec3::Y)).normalize();
    let mut floor = square(10.0, 0.0, true, 0);
    floor.normals = vec![Vec3::Y; 4];
    let mut scene = Scene::new(
        "stretched",
        vec![Mesh::single("floor", floor)],
        vec![Material::diffuse("floor", Vec3::splat(ALBEDO))],
        vec![Instance {
            mesh: 0,
            transform: m,
        }],
        Camera::look_at(normal * 0.5, Vec3::ZERO, 0.5f32.to_radians()),
    );
    scene.lights = vec![PunctualLight {
        kind: PunctualKind::Directional,
        direction: -normal,
        ..point(Vec3::ZERO, 2.0)
    }];
    let rgba = render(&gpu.ctx, &scene, settings(16, 16, 1, 3), 4);
    assert_converges_to(
        &rgba,
        [lambert(2.0); 3],
        Z,
        "stretched floor lit along its normal",
    );
}

#[test]
fn cut_out_emitters_emit_only_where_covered() {
    let Some(gpu) = gpu("cut_out_emitters_emit_only_where_covered") else {
        return;
    };
    // The lit plane's light, alpha-masked on one half: next-event estimation must skip the hole
    // as BSDF rays (which pass through it) do, or the two strategies disagree.
    let (half, height, radiance) = (0.3f32, 1.0f32, 6.0f32);
    let mut scene = builtin::lit_plane(half, height, radiance, ALBEDO, true);
    let tex = add_texture(&mut scene, 2, 1, vec![255, 255, 255, 0, 255, 255, 255, 255]);
    split_light_uvs(&mut scene);
    scene.materials[1].base_color_texture = Some(tex);
    scene.materials[1].alpha_mode = AlphaMode::Mask { cutoff: 0.5 };
    // 160 samples: at 64 the mean could not tell a 2% bias.
    let rgba = render(&gpu.ctx, &scene, settings(32, 32, 1, 8), 160);
    let e = builtin::square_light_irradiance(half, height, radiance) as f64;
    assert_converges_to(&rgba, [lambert(0.5 * e); 3], Z, "half-masked emitter");
}

#[test]
fn stacked_blended_instances_multiply_their_transmittance() {
    let Some(gpu) = gpu("stacked_blended_instances_multiply_their_transmittance") else {
        return;
    };
    // Two instances of one alpha-0.5 BLEND occluder between the light and the floor: each must
    // draw its own coverage, so a quarter of the light gets through, not a half.
    let (half, height, radiance) = (0.2f32, 1.0f32, 10.0f32);
    let mut scene = builtin::lit_plane(half, height, radiance, ALBEDO, true);
    let mut m = Material {
        alpha_mode: AlphaMode::Blend,
        ..Material::diffuse("occluder", Vec3::splat(0.5))
    };
    m.base_color.w = 0.5;
    add_mesh(
        &mut scene,
        Mesh::single("occluder", square(2.0, 0.0, false, 0)),
        m,
    );
    let mesh = scene.meshes.len() as u32 - 1;
    scene.instances.pop();
    for y in [0.7f32, 0.8] {
        scene.instances.push(Instance {
            mesh,
            transform: Mat4::from_translation(Vec3::new(0.0, y, 0.0)),
        });
    }
    // 1024 samples: at 64 the mean could not tell a 2% bias (the occluders halve and halve
    // again the light that reaches the floor, and the noise stays).
    let rgba = render(&gpu.ctx, &scene, settings(32, 32, 1, 12), 1024);
    let e = builtin::square_light_irradiance(half, height, radiance) as f64;
    assert_converges_to(
        &rgba,
        [lambert(0.25 * e); 3],
        Z,
        "two stacked 50% occluders",
    );
}

#[test]
fn normal_maps_tilt_the_shading_normal_the_gltf_way() {
    let Some(gpu) = gpu("normal_maps_tilt_the_shading_normal_the_gltf_way") else {
        return;
    };
    // A floor whose 1x1 normal map tilts the normal 30 degrees, towards +X (the tangent, +U) or
    // towards -Z (glTF's +Y is up in the image, and V grows along +Z here), under a directional
    // light from the tilted side: cos(light, mapped normal) ~ 1 where the unmapped floor gives
    // cos 30. With vertex tangents and with the tangents the shader derives from UVs.
    let tilt = 30f32.to_radians();
    let encode = |v: f32| ((v * 0.5 + 0.5) * 255.0).round() as u8;
    let decode = |b: u8| b as f32 / 255.0 * 2.0 - 1.0;
    for (towards_x, with_tangents, scale) in [
        (true, true, 1.0f32),
        (false, true, 1.0),
        (true, false, 1.0),
        (false, false, 1.0),
        (true, true, 0.5),
    ] {
        let n_ts = if towards_x {
            Vec3::new(tilt.sin(), 0.0, tilt.cos())
        } else {
            Vec3::new(0.0, tilt.sin(), tilt.cos())
        };
        let texel = [encode(n_ts.x), encode(n_ts.y), encode(n_ts.z), 255];
        let mut scene = floor_scene(0.5);
        let tex = add_texture(&mut scene, 1, 1, texel.to_vec());
        scene.materials[0].normal_texture = Some(tex);
        scene.materials[0].normal_scale = scale;
        let floor = &mut scene.meshes[0].primitives[0];
        floor.normals = vec![Vec3::Y; 4];
        if with_tangents {
            floor.tangents = vec![glam::Vec4::new(1.0, 0.0, 0.0, 1.0); 4];
        }
        // The shader's mapped normal: T x + B y + N z with B = cross(N, T) w = -Z.
        let d = Vec3::new(
            decode(texel[0]) * scale,
            decode(texel[1]) * scale,
            decode(texel[2]),
        );
        let mapped = (Vec3::X * d.x - Vec3::Z * d.y + Vec3::Y * d.z).normalize();
        let from = if towards_x {
            Vec3::new(tilt.sin(), tilt.cos(), 0.0)
        } else {
            Vec3::new(0.0, tilt.cos(), -tilt.sin())
        };
        scene.lights = vec![PunctualLight {
            kind: PunctualKind::Directional,
            direction: -from,
            ..point(Vec3::ZERO, 2.0)
        }];
        let rgba = render(&gpu.ctx, &scene, settings(16, 16, 1, 3), 4);
        let want = lambert(2.0 * f64::from(mapped.dot(from)));
        assert_converges_to(
            &rgba,
            [want; 3],
            Z,
            &format!(
                "normal map towards {} (tangents {with_tangents}, scale {scale})",
                if towards_x { "+X" } else { "-Z" }
            ),
        );
    }
}
