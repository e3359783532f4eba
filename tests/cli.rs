//! The command-line contract: outputs of the asked size with finite values, and bad arguments
//! rejected with exit code 2 and a message, before any rendering and without leaving files.

use crate::common;
use crate::gltf_writer;

use common::cli::{stderr, table_rows, temp_dir, vkrt};
use std::path::Path;

#[test]
fn render_writes_exr_and_png_of_the_asked_size() {
    let Some(_gpu) = common::gpu("render_writes_exr_and_png_of_the_asked_size") else {
        return;
    };
    let dir = temp_dir("render");
    let exr = dir.join("cornell.exr");
    let png = dir.join("cornell.png");
    let out = vkrt(&[
        "render",
        "--width",
        "48",
        "--height",
        "32",
        "--spp",
        "4",
        "--seed",
        "9",
        "-o",
        exr.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "vkrt render failed: {}", stderr(&out));
    let summary = String::from_utf8_lossy(&out.stdout);
    assert!(summary.contains("Mrays/s"), "no summary line: {summary}");

    let (w, h, rgba, attrs) = vkrt::output::read_exr(&exr).expect("read exr");
    assert_eq!((w, h), (48, 32));
    assert_eq!(rgba.len(), 48 * 32 * 4);
    assert!(
        rgba.iter().all(|v| v.is_finite()),
        "non-finite values in the EXR"
    );
    assert!(rgba.chunks_exact(4).any(|p| p[0] > 0.0), "the EXR is black");
    assert_eq!(attrs.get("vkrt.spp").map(String::as_str), Some("4"));
    assert_eq!(attrs.get("vkrt.seed").map(String::as_str), Some("9"));
    assert_eq!(attrs.get("vkrt.scene").map(String::as_str), Some("cornell"));
    assert_eq!(
        attrs.get("vkrt.sampler").map(String::as_str),
        Some("sobol"),
        "the default"
    );
    assert!(attrs.contains_key("vkrt.version"));

    let img = image::open(&png).expect("decode png").to_rgba8();
    assert_eq!(img.dimensions(), (48, 32));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--dump-graph` writes the compiled graph of the render's last frame as DOT that parses, with
/// the path tracer's passes in level clusters; the summary reports the frame's counts.
#[test]
fn render_dumps_its_graph_as_dot() {
    let Some(_gpu) = common::gpu("render_dumps_its_graph_as_dot") else {
        return;
    };
    let dir = temp_dir("dump-graph");
    let dot = dir.join("graph/frame.dot");
    let png = dir.join("x.png");
    let out = vkrt(&[
        "render",
        "--width",
        "16",
        "--height",
        "16",
        "--spp",
        "2",
        "-o",
        png.to_str().unwrap(),
        "--dump-graph",
        dot.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "vkrt render failed: {}", stderr(&out));
    let summary = String::from_utf8_lossy(&out.stdout);
    assert!(
        summary.contains("passes in") && summary.contains("barrier calls"),
        "no frame summary: {summary}"
    );
    let text = std::fs::read_to_string(&dot).expect("DOT written");
    let parsed = common::dot::parse(&text);
    assert!(parsed.clusters.contains_key("cluster_level_0"));
    let has = |pass: &str| {
        (parsed.nodes.values())
            .filter(|(_, c)| c.as_deref().is_some_and(|c| c.starts_with("cluster_level")))
            .any(|(a, _)| a.get("label").is_some_and(|l| l.starts_with(pass)))
    };
    // The last frame with samples: it traces and folds; it copies only its counters to the host,
    // so no read-back is in it and its display pass is culled (drawn outside every level).
    for pass in ["clear counters", "trace 0", "accumulate 0"] {
        assert!(has(pass), "pass {pass} is not in a level cluster");
    }
    for pass in ["display", "readback"] {
        assert!(!has(pass), "pass {pass} runs in the steady state");
    }
    assert!(parsed.nodes.contains_key("memory"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--raw-rays` adds the traversal ceiling per backend: every logged ray replayed, and a
/// positive rate ratio. `--samplers` gives relMSE at 16, 64 and 256 spp per
/// sampler, falling as samples grow, and the efficiency ratio.
#[test]
fn bench_measures_the_traversal_ceiling_and_the_samplers() {
    let Some(_gpu) = common::gpu("bench_measures_the_traversal_ceiling_and_the_samplers") else {
        return;
    };
    let out = vkrt(&[
        "bench",
        "--width",
        "12",
        "--height",
        "12",
        "--spp",
        "2",
        "--raw-rays",
    ]);
    assert!(
        out.status.success(),
        "vkrt bench --raw-rays failed: {}",
        stderr(&out)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    // | scene | backend | size | path Mrays/s | bare Mrays/s | path / bare | replayed | hits |
    let ceiling = text.split("traversal ceiling").nth(1).unwrap_or_default();
    let rows = table_rows(ceiling, "cornell");
    assert_eq!(rows.len(), 2, "one ceiling row per backend: {text}");
    for r in &rows {
        // A timing ratio: only its form is tested (speed is for benchmarks; at 12x12 and two
        // frames the bare pass has measured slower than the path tracer under load).
        let ratio: f64 = r[5].parse().expect("path / bare");
        assert!(ratio.is_finite() && ratio > 0.0, "{r:?}");
        assert_eq!(r[6], "1.0000", "every ray replayed: {r:?}");
    }

    let out = vkrt(&[
        "bench",
        "--width",
        "8",
        "--height",
        "8",
        "--samplers",
        "--reference-spp",
        "512",
    ]);
    assert!(
        out.status.success(),
        "vkrt bench --samplers failed: {}",
        stderr(&out)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    // | scene | size | sampler | spp | time | relMSE | efficiency |
    let rows = table_rows(&text, "cornell");
    assert_eq!(rows.len(), 6, "{text}");
    for (sampler, rows) in [("independent", &rows[..3]), ("sobol", &rows[3..])] {
        let spp: Vec<&str> = rows.iter().map(|r| r[3]).collect();
        assert_eq!(spp, ["16", "64", "256"], "{text}");
        assert!(rows.iter().all(|r| r[2] == sampler), "{text}");
        let relmse: Vec<f64> = rows.iter().map(|r| r[5].parse().expect("relMSE")).collect();
        assert!(
            relmse[0] > relmse[2] && relmse[2] > 0.0,
            "{sampler}: {relmse:?}"
        );
    }
    assert!(rows[..3].iter().all(|r| r[6] == "1.000"), "{text}");
    let out = vkrt(&["bench", "--samplers", "--reference-spp", "1"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("--reference-spp must be at least 2"),
        "{}",
        stderr(&out)
    );
}

/// `vkrt export` writes the Cornell box for another renderer (no device needed); a scene it
/// cannot write exactly (the textured Beacon) is exit 2 naming the material, with nothing
/// written.
#[test]
fn export_writes_a_scene_for_another_renderer_or_says_why_not() {
    let dir = temp_dir("export");
    let out = dir.join("cornell");
    let run = vkrt(&[
        "export",
        "cornell",
        "--width",
        "32",
        "--height",
        "24",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let json = std::fs::read_to_string(out.join("scene.json")).expect("scene.json");
    assert!(
        json.contains("\"width\": 32") && json.contains("\"shapes\""),
        "{json}"
    );
    let objs = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "obj")
        })
        .count();
    assert_eq!(objs, 4, "one OBJ per placed primitive");

    let beacon = model("Beacon/Beacon.glb");
    let material = gltf_json("Beacon/Beacon.gltf")["materials"][0]["name"]
        .as_str()
        .expect("Beacon's material has a name")
        .to_string();
    let refused = dir.join("beacon");
    let run = vkrt(&["export", &beacon, "-o", refused.to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    assert!(
        stderr(&run).contains(&format!(
            "material 0 ('{material}') cannot be exported exactly: it is textured"
        )),
        "{}",
        stderr(&run)
    );
    assert!(!refused.exists(), "nothing written");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--mode ao` writes AO in [0, 1] with R = G = B, partly occluded on average in the Cornell box.
#[test]
fn render_mode_ao_writes_grey_ao() {
    let Some(_gpu) = common::gpu("render_mode_ao_writes_grey_ao") else {
        return;
    };
    let dir = temp_dir("render-ao");
    let exr = dir.join("ao.exr");
    let png = dir.join("ao.png");
    let out = vkrt(&[
        "render",
        "cornell",
        "--mode",
        "ao",
        "--ao-radius",
        "0.5",
        "--ao-rays",
        "2",
        "--width",
        "32",
        "--height",
        "32",
        "--spp",
        "8",
        "-o",
        exr.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "vkrt render --mode ao failed: {}",
        stderr(&out)
    );
    let (w, h, rgba, attrs) = vkrt::output::read_exr(&exr).expect("read exr");
    assert_eq!((w, h), (32, 32));
    for p in rgba.chunks_exact(4) {
        assert!(
            (0.0..=1.0).contains(&p[0]) && p[0] == p[1] && p[1] == p[2],
            "{p:?}"
        );
    }
    assert_eq!(attrs.get("vkrt.spp").map(String::as_str), Some("8"));
    // Walls meeting at corners occlude; nothing is fully dark or fully open on average.
    let mean = rgba.chunks_exact(4).map(|p| p[0] as f64).sum::<f64>() / (w * h) as f64;
    assert!((0.3..0.97).contains(&mean), "mean AO {mean}");
    let img = image::open(&png).expect("decode png").to_rgba8();
    assert_eq!(img.dimensions(), (32, 32));

    // The real-time stages from the command line: half resolution, interleaved, all filters.
    let filtered = dir.join("ao-full.exr");
    let out = vkrt(&[
        "render",
        "cornell",
        "--mode",
        "ao",
        "--ao-half-res",
        "--ao-interleave",
        "--ao-filter",
        "full",
        "--width",
        "32",
        "--height",
        "32",
        "--spp",
        "8",
        "-o",
        filtered.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "filtered AO failed: {}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("filter full, half resolution, interleaved"),
        "{stdout}"
    );
    let (_, _, full, _) = vkrt::output::read_exr(&filtered).expect("read exr");
    let mean_full = full.chunks_exact(4).map(|p| p[0] as f64).sum::<f64>() / (w * h) as f64;
    assert!(
        (0.3..0.97).contains(&mean_full),
        "mean filtered AO {mean_full}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn assert_usage_error(args: &[&str], needle: &str) {
    let out = vkrt(args);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{args:?}: expected exit 2, got {:?}: {}",
        out.status,
        stderr(&out)
    );
    let err = stderr(&out);
    assert!(
        err.contains(needle),
        "{args:?}: message does not mention '{needle}': {err}"
    );
}

#[test]
fn bad_arguments_exit_2_with_a_message() {
    let dir = temp_dir("bad");
    let ok = dir.join("x.exr");
    let ok = ok.to_str().unwrap();
    assert_usage_error(&["render", "--width", "0", "-o", ok], "image size 0x512");
    assert_usage_error(&["render", "--height", "0", "-o", ok], "image size 512x0");
    assert_usage_error(&["render", "--spp", "0", "-o", ok], "--spp");
    assert_usage_error(&["render", "--width", "abc"], "invalid value");
    let jpg = dir.join("x.jpg");
    assert_usage_error(&["render", "-o", jpg.to_str().unwrap()], "x.jpg");
    // A regular file where a directory should be: unwritable whoever runs the test.
    let file = dir.join("a-file");
    std::fs::write(&file, b"").unwrap();
    let under_file = file.join("out.exr");
    assert_usage_error(&["render", "-o", under_file.to_str().unwrap()], "out.exr");
    assert_usage_error(&["render", "no-such-scene", "-o", ok], "no-such-scene");
    assert_usage_error(&["render", "--clamp", "-1", "-o", ok], "--clamp");
    let ao = ["render", "--mode", "ao", "-o", ok];
    assert_usage_error(&[&ao[..], &["--ao-radius", "-1"]].concat(), "--ao-radius");
    assert_usage_error(&[&ao[..], &["--ao-radius", "far"]].concat(), "--ao-radius");
    assert_usage_error(&[&ao[..], &["--ao-rays", "0"]].concat(), "--ao-rays");
    assert_usage_error(&[&ao[..], &["--ao-filter", "blur"]].concat(), "--ao-filter");
    for seconds in ["0", "-1", "nan", "inf"] {
        let arg = format!("--seconds={seconds}");
        assert_usage_error(&["view", "--headless", &arg], "--seconds");
    }
    // Nothing was written by any of them.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect();
    assert_eq!(
        left,
        vec![std::ffi::OsString::from("a-file")],
        "files left behind"
    );
    assert!(!Path::new(ok).exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn info_lists_devices() {
    let out = vkrt(&["info"]);
    assert!(out.status.success(), "vkrt info failed: {}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("validation layer:"), "{text}");
    if common::gpu("info_lists_devices").is_some() {
        assert!(
            text.contains("ray query: yes"),
            "a ray-query device exists but info says: {text}"
        );
    }
}

/// A model of tests/data/models: part of the repository, so a missing one fails the test.
fn model(path: &str) -> String {
    let full = format!("{}/tests/data/models/{path}", env!("CARGO_MANIFEST_DIR"));
    assert!(
        Path::new(&full).is_file(),
        "{full} is missing: the test models are committed with the repository"
    );
    full
}

/// A .gltf model's JSON.
fn gltf_json(path: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(model(path)).expect("read the model");
    serde_json::from_str(&text).expect("the model is JSON")
}

fn suzanne() -> String {
    model("Suzanne/Suzanne.gltf")
}

#[test]
fn scene_options_are_checked_before_rendering() {
    let dir = temp_dir("scene-options");
    let ok = dir.join("x.png");
    let ok = ok.to_str().unwrap();
    assert_usage_error(&["render", "--camera", "0", "-o", ok], "--camera");
    assert_usage_error(&["render", "--env", "1,2", "-o", ok], "--env 1,2");
    assert_usage_error(&["render", "--env", "-1", "-o", ok], "not negative");
    assert_usage_error(&["render", "--env", "nosuch.exr", "-o", ok], "nosuch.exr");
    assert_usage_error(&["render", "--env-rotate", "30", "-o", ok], "--env-rotate");
    assert!(!Path::new(ok).exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn broken_scene_files_exit_1_naming_the_file() {
    let dir = temp_dir("broken");
    let bad = dir.join("broken.gltf");
    std::fs::write(&bad, b"{ not json").unwrap();
    let png = dir.join("x.png");
    let out = vkrt(&["render", bad.to_str().unwrap(), "-o", png.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("broken.gltf"), "{}", stderr(&out));
    // A camera the file does not have.
    let out = vkrt(&[
        "render",
        &suzanne(),
        "--camera",
        "nope",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("nope"), "{}", stderr(&out));
    assert!(!png.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A buffer URI that climbs out of the model's folder is exit 1 naming it, from every front end
/// that loads scenes, and nothing is written; `--allow-outside-paths` lets it load.
#[test]
fn uris_outside_the_models_folder_need_allow_outside_paths() {
    let dir = temp_dir("outside-paths");
    let model = dir.join("model");
    std::fs::create_dir_all(&model).unwrap();
    let writer = gltf_writer::export_scene(&vkrt::scene::builtin::cornell_box());
    std::fs::write(dir.join("cornell.bin"), &writer.bin).unwrap();
    let file = model.join("cornell.gltf");
    let doc = writer.with_buffer(Some("../cornell.bin".into()));
    std::fs::write(&file, serde_json::to_vec(&doc).unwrap()).unwrap();
    let (file, png) = (file.to_str().unwrap(), dir.join("x.png"));
    let png = png.to_str().unwrap();
    for args in [
        vec!["render", file, "-o", png],
        vec!["bench", file],
        vec!["cameras", file],
        vec!["view", file, "--headless", "--frames", "1"],
    ] {
        let out = vkrt(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {}", stderr(&out));
        let err = stderr(&out);
        assert!(
            err.contains("'../cornell.bin' climbs out") && err.contains("--allow-outside-paths"),
            "{args:?}: {err}"
        );
    }
    assert!(!Path::new(png).exists());
    let out = vkrt(&["cameras", file, "--allow-outside-paths"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let out = vkrt(&[
        "render",
        file,
        "--allow-outside-paths",
        "--width",
        "8",
        "--height",
        "8",
        "--spp",
        "1",
        "-o",
        png,
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(Path::new(png).exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `vkrt scene-info` lists what a file holds; `--variant` must name one of its variants (exit 1
/// listing them) and is a usage error on a built-in scene (exit 2).
#[test]
fn scene_info_lists_cameras_variants_animations_extensions_and_lights() {
    let dir = temp_dir("scene-info");
    let mut writer = gltf_writer::export_scene(&vkrt::scene::builtin::cornell_box());
    writer.root["extensions"] =
        serde_json::json!({ "KHR_materials_variants": { "variants": [{ "name": "Night" }] } });
    writer.root["animations"] =
        serde_json::json!([{ "name": "door", "channels": [], "samplers": [] }]);
    writer.use_extension("KHR_materials_variants", false);
    writer.use_extension("EXT_something_else", false);
    let file = dir.join("box.gltf");
    writer.write_embedded(&file);
    let file = file.to_str().unwrap();
    let out = vkrt(&["scene-info", file]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    for line in [
        "scene: box",
        "variants: 1\n0\tNight",
        "animations: 1\n0\tdoor",
        "extensions: 5\n0\tKHR_materials_specular (read)",
        "3\tKHR_materials_variants (read)\n4\tEXT_something_else (ignored)",
        "lights: 0 point, 0 spot, 0 directional, 2 emissive triangles, environment none",
    ] {
        assert!(text.contains(line), "{line:?} not in:\n{text}");
    }
    let png = dir.join("x.png");
    let out = vkrt(&[
        "render",
        file,
        "--variant",
        "Day",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("no variant named 'Day' (the file's variants are 'Night')"),
        "{}",
        stderr(&out)
    );
    assert_usage_error(
        &["render", "--variant", "Night", "-o", png.to_str().unwrap()],
        "--variant",
    );
    assert!(!png.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--frames A..B --fps F` renders each frame posed at its time to numbered files: a glTF
/// Cornell box whose light slides out of view over one second gives a bright frame 0 and a
/// dark frame 2 (at 2 fps, t = 1). `--time` and `--frames` are usage errors where they cannot
/// apply.
#[test]
fn frames_render_an_animation_to_numbered_files() {
    let dir = temp_dir("frames");
    let mut writer = gltf_writer::export_scene(&vkrt::scene::builtin::cornell_box());
    // The light is the node of the emitting mesh: slide it 10 m up by t = 1.
    let nodes = writer.root["nodes"].as_array().expect("nodes").len();
    let light = (0..nodes)
        .find(|&n| {
            let mesh = writer.root["nodes"][n]["mesh"].as_u64();
            mesh.is_some_and(|m| {
                let material =
                    writer.root["meshes"][m as usize]["primitives"][0]["material"].as_u64();
                material.is_some_and(|k| writer.root["materials"][k as usize]["name"] == "light")
            })
        })
        .expect("the light's node");
    // Exported with a matrix, which glTF cannot animate: TRS instead (the box's nodes are at
    // the identity).
    let node = writer.root["nodes"][light].as_object_mut().expect("a node");
    assert_eq!(
        node.remove("matrix"),
        Some(gltf_writer::matrix(&glam::Mat4::IDENTITY))
    );
    let times = writer.data(&[0.0f32, 1.0], gltf_writer::FLOAT, "SCALAR", 2, false);
    let moves = writer.data(
        &[0.0f32, 0.0, 0.0, 0.0, 10.0, 0.0],
        gltf_writer::FLOAT,
        "VEC3",
        2,
        false,
    );
    writer.root["animations"] = serde_json::json!([{
        "samplers": [{ "input": times, "output": moves }],
        "channels": [{ "sampler": 0, "target": { "node": light, "path": "translation" } }],
    }]);
    let file = dir.join("box.gltf");
    writer.write_embedded(&file);
    let file = file.to_str().unwrap();
    let exr = dir.join("f.exr");
    let exr_s = exr.to_str().unwrap();
    assert_usage_error(&["render", "--time", "1", "-o", exr_s], "--time");
    assert_usage_error(&["render", file, "--frames", "0..2", "-o", exr_s], "--fps");
    assert_usage_error(
        &[
            "render", file, "--frames", "2..2", "--fps", "2", "-o", exr_s,
        ],
        "--frames",
    );
    assert!(!dir.join("f.0000.exr").exists());
    let Some(_gpu) = common::gpu("frames_render_an_animation_to_numbered_files") else {
        return;
    };
    let out = vkrt(&[
        "render", file, "--frames", "0..3", "--fps", "2", "--width", "16", "--height", "16",
        "--spp", "4", "-o", exr_s,
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let mean = |frame: u32| {
        let path = dir.join(format!("f.{frame:04}.exr"));
        let (_, _, rgba, _) =
            vkrt::output::read_exr(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        rgba.iter().step_by(4).map(|&r| r as f64).sum::<f64>() / (16.0 * 16.0)
    };
    let (first, last) = (mean(0), mean(2));
    println!("mean red: frame 0 {first:.4}, frame 2 {last:.4}");
    assert!(dir.join("f.0001.exr").exists());
    assert!(
        first > 0.05 && last < 0.2 * first,
        "the light did not leave: {first} then {last}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gltf_files_render_with_a_default_or_given_environment() {
    let Some(_gpu) = common::gpu("gltf_files_render_with_a_default_or_given_environment") else {
        return;
    };
    let dir = temp_dir("gltf");
    let exr = dir.join("s.exr");
    let small = ["--width", "24", "--height", "24", "--spp", "2"];
    let mut args = vec!["render", "-o", exr.to_str().unwrap()];
    let model = suzanne();
    args.insert(1, &model);
    args.extend(small);
    let out = vkrt(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("uniform environment of radiance 1"),
        "no log line about the default environment: {}",
        stderr(&out)
    );
    let (_, _, rgba, _) = vkrt::output::read_exr(&exr).expect("exr");
    // The corner is background: the default environment's radiance 1.
    assert!((rgba[0] - 1.0).abs() < 1e-6, "corner {:?}", &rgba[..4]);

    // An environment map from a file, rotated: the corner shows the map, not the default.
    let env = dir.join("sky.exr");
    let sky: Vec<f32> = (0..8 * 4).flat_map(|_| [0.25f32, 0.5, 0.75, 1.0]).collect();
    let meta = vkrt::output::ImageMeta {
        sampler: String::new(),
        spp: 1,
        seed: 0,
        scene: "sky".into(),
        max_depth: 0,
        denoiser: String::new(),
        attributes: Vec::new(),
    };
    vkrt::output::write_exr(&env, 8, 4, &sky, &meta).expect("write sky");
    let mut args = vec!["render", &model, "-o", exr.to_str().unwrap()];
    args.extend(small);
    args.extend(["--env", env.to_str().unwrap(), "--env-rotate", "45"]);
    let out = vkrt(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        !stderr(&out).contains("uniform environment"),
        "{}",
        stderr(&out)
    );
    let (_, _, rgba, _) = vkrt::output::read_exr(&exr).expect("exr");
    assert!(
        (rgba[0] - 0.25).abs() < 1e-6 && (rgba[2] - 0.75).abs() < 1e-6,
        "corner {:?}",
        &rgba[..4]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn both_backends_render_the_same_pixels() {
    let Some(_gpu) = common::gpu("both_backends_render_the_same_pixels") else {
        return;
    };
    let dir = temp_dir("backends");
    let mut images = Vec::new();
    for backend in ["query", "pipeline"] {
        let exr = dir.join(format!("{backend}.exr"));
        let out = vkrt(&[
            "render",
            "--backend",
            backend,
            "--width",
            "16",
            "--height",
            "16",
            "--spp",
            "2",
            "-o",
            exr.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "--backend {backend}: {}",
            stderr(&out)
        );
        images.push(vkrt::output::read_exr(&exr).expect("exr").2);
    }
    assert_eq!(
        images[0], images[1],
        "same seed, different backends, different pixels"
    );
    // `bench` timing both: tests/cli_flags.rs.
    let out = vkrt(&["info"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("--backend auto: ray query"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// What Blender exports for a room lit by an Emission shader stronger than 1: the emitter is
/// written as emissiveFactor x KHR_materials_emissive_strength above 1, and the file renders with
/// no environment at all, the same image as `--env 0`, with no warning. The same file with its
/// emitter dimmed to a glow (at most 1) gets the default environment and the warning.
#[test]
fn a_file_lit_by_an_emitter_brighter_than_one_gets_no_environment() {
    let Some(_gpu) = common::gpu("a_file_lit_by_an_emitter_brighter_than_one_gets_no_environment")
    else {
        return;
    };
    let dir = temp_dir("emitter-light");
    let scene = vkrt::scene::builtin::cornell_box();
    assert!(
        scene
            .materials
            .iter()
            .any(|m| m.emission.max_element() > 1.0),
        "the Cornell box's light must be brighter than 1 for this test"
    );
    let file = dir.join("cornell.gltf");
    let mut writer = gltf_writer::export_scene(&scene);
    writer.write_embedded(&file);
    let small = [
        "--width", "24", "--height", "24", "--spp", "4", "--seed", "3",
    ];
    let render = |extra: &[&str], out: &Path| {
        let mut args = vec![
            "render",
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend(small);
        args.extend(extra);
        let o = vkrt(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        (vkrt::output::read_exr(out).expect("exr").2, stderr(&o))
    };
    let (default, log) = render(&[], &dir.join("default.exr"));
    assert!(
        !log.contains("environment"),
        "a warning for a lit file: {log}"
    );
    let (dark, _) = render(&["--env", "0"], &dir.join("env0.exr"));
    assert_eq!(default, dark, "the default render differs from --env 0");

    // Dim every emitter to a glow: now the file has no light rig and gets the sky.
    for m in writer.root["materials"].as_array_mut().unwrap() {
        if let Some(ext) = m.get_mut("extensions") {
            if let Some(map) = ext.as_object_mut() {
                map.remove("KHR_materials_emissive_strength");
            }
        }
    }
    writer.write_embedded(&file);
    let (glow, log) = render(&[], &dir.join("glow.exr"));
    assert!(
        log.contains("uniform environment of radiance 1"),
        "no warning: {log}"
    );
    let (glow_dark, _) = render(&["--env", "0"], &dir.join("glow0.exr"));
    let sum = |img: &[f32]| img.iter().map(|&v| v as f64).sum::<f64>();
    assert!(
        sum(&glow) > 1.5 * sum(&glow_dark),
        "the default environment added no light: {} vs {}",
        sum(&glow),
        sum(&glow_dark)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_gltf_file_of_another_version_exits_1_naming_file_and_version() {
    let dir = temp_dir("version");
    let file = dir.join("future.gltf");
    let mut writer = gltf_writer::export_scene(&vkrt::scene::builtin::cornell_box());
    writer.root["asset"]["version"] = serde_json::json!("3.0");
    writer.write_embedded(&file);
    let png = dir.join("x.png");
    let out = vkrt(&[
        "render",
        file.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("future.gltf") && err.contains("glTF version 3.0"),
        "{err}"
    );
    assert!(!png.exists(), "an output was written for a refused file");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--sampler` picks where paths' random numbers come from, and the EXR records it: the two
/// samplers give different pictures of the same scene; an unknown sampler is a usage error.
#[test]
fn the_sampler_is_chosen_and_recorded() {
    let Some(_gpu) = common::gpu("the_sampler_is_chosen_and_recorded") else {
        return;
    };
    let dir = temp_dir("sampler");
    let mut images = Vec::new();
    for sampler in ["sobol", "independent"] {
        let exr = dir.join(format!("{sampler}.exr"));
        let out = vkrt(&[
            "render",
            "--width",
            "16",
            "--height",
            "16",
            "--spp",
            "2",
            "--sampler",
            sampler,
            "-o",
            exr.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "--sampler {sampler}: {}",
            stderr(&out)
        );
        let (_, _, rgba, attrs) = vkrt::output::read_exr(&exr).expect("read exr");
        assert_eq!(attrs.get("vkrt.sampler").map(String::as_str), Some(sampler));
        assert!(rgba.iter().all(|v| v.is_finite()));
        images.push(rgba);
    }
    assert_ne!(images[0], images[1], "both samplers gave the same numbers");
    let out = vkrt(&["render", "--sampler", "halton", "-o", "x.exr"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("halton"), "{}", stderr(&out));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scene larger than `--memory-limit` allows fails with what was being allocated, the scene's
/// totals and the device's budget: exit 1, and no output file. The same scene renders with room.
/// Beacon's totals are read from its files: the triangles its one node's mesh indexes, and its
/// images decoded to RGBA8.
#[test]
fn a_scene_beyond_the_memory_limit_exits_1_saying_what_did_not_fit() {
    let Some(_gpu) = common::gpu("a_scene_beyond_the_memory_limit_exits_1_saying_what_did_not_fit")
    else {
        return;
    };
    let dir = temp_dir("memory-limit");
    let exr = dir.join("beacon.exr");
    let beacon = model("Beacon/Beacon.gltf");
    let json = gltf_json("Beacon/Beacon.gltf");
    let nodes = json["nodes"].as_array().expect("nodes");
    assert_eq!(
        nodes.len(),
        1,
        "Beacon is one node: the count below assumes it"
    );
    let mesh = &json["meshes"][nodes[0]["mesh"].as_u64().expect("a mesh") as usize];
    let triangles: u64 = (mesh["primitives"].as_array().unwrap().iter())
        .map(|p| {
            json["accessors"][p["indices"].as_u64().unwrap() as usize]["count"]
                .as_u64()
                .unwrap()
                / 3
        })
        .sum();
    let images = json["images"].as_array().expect("images");
    let folder = Path::new(&beacon).parent().unwrap();
    let decoded: u64 = (images.iter())
        .map(|i| image::image_dimensions(folder.join(i["uri"].as_str().unwrap())).expect("image"))
        .map(|(w, h)| 4 * u64::from(w) * u64::from(h))
        .sum();
    let name = Path::new(&beacon).file_stem().unwrap().to_str().unwrap();
    let args = |limit: &'static str| {
        vec![
            "render",
            beacon.as_str(),
            "--env",
            "1",
            "--width",
            "16",
            "--height",
            "16",
            "--spp",
            "1",
            "--memory-limit",
            limit,
            "-o",
            exr.to_str().unwrap(),
        ]
    };
    // The least limit vkrt takes; Beacon's upload needs about 1 MiB.
    let out = vkrt(&args("1M"));
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    for needle in [
        format!("uploading scene '{name}'"),
        format!("{triangles} triangles"),
        format!(
            "{} images of {:.1} MiB decoded",
            images.len(),
            decoded as f64 / f64::from(1 << 20)
        ),
        "out of device memory allocating".into(),
        "budget 1.0 MiB".into(),
        "--memory-limit 1.0 MiB".into(),
    ] {
        assert!(
            err.contains(&needle),
            "the message must say {needle:?}: {err}"
        );
    }
    assert!(!exr.exists(), "no output file");
    let out = vkrt(&args("512M"));
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(exr.exists());
    assert_usage_error(&["render", "--memory-limit", "lots"], "--memory-limit lots");
    let _ = std::fs::remove_dir_all(&dir);
}
