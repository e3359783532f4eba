//! The egui panels. Every widget that drives a named setting records where it was drawn, so
//! tests can click it (xdotool in a window, injected pointer events headless) and the log can
//! say where it is.

use super::app::{App, Settings};
use super::script::View;
use crate::render::techniques::ao::AoFilter;
use crate::render::LightSampler;
use std::collections::BTreeMap;

/// What the panels asked for besides setting changes.
#[derive(Default)]
pub struct UiRequests {
    pub open: Option<String>,
    pub screenshot: Option<String>,
    pub camera: Option<usize>,
}

/// Widget rectangles by setting name, in physical pixels (x, y, w, h).
pub type Layout = BTreeMap<String, [f32; 4]>;

pub fn draw(ui: &mut egui::Ui, app: &mut App, layout: &mut Layout) -> UiRequests {
    let mut requests = UiRequests::default();
    let ppp = ui.ctx().pixels_per_point();
    let mut note = |name: &str, r: &egui::Response| {
        layout.insert(
            name.to_string(),
            [
                r.rect.min.x * ppp,
                r.rect.min.y * ppp,
                r.rect.width() * ppp,
                r.rect.height() * ppp,
            ],
        );
    };
    egui::Panel::left("vkrt settings")
        .resizable(false)
        .exact_size(270.0)
        .show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                // Errors (a file that would not open, a view the device lacks) stay on top of
                // the panel until dismissed; the scene and the view go on as they were.
                if let Some(error) = app.error.clone() {
                    ui.colored_label(egui::Color32::from_rgb(255, 110, 90), error);
                    if ui.button("Dismiss").clicked() {
                        app.error = None;
                    }
                    ui.separator();
                }
                render_section(ui, app, &mut note);
                ao_section(ui, app, &mut note);
                stats_section(ui, app);
                scene_section(ui, app, &mut requests, &mut note);
            });
        });
    requests
}

type Note<'a> = dyn FnMut(&str, &egui::Response) + 'a;

fn render_section(ui: &mut egui::Ui, app: &mut App, note: &mut Note<'_>) {
    egui::CollapsingHeader::new("Render")
        .default_open(true)
        .show(ui, |ui| {
            let s: &mut Settings = &mut app.settings;
            egui::ComboBox::from_id_salt("view")
                .selected_text(view_label(s.view))
                .show_ui(ui, |ui| {
                    for v in View::ALL {
                        ui.selectable_value(&mut s.view, v, view_label(v));
                    }
                });
            let r = ui.add(
                egui::Slider::new(&mut s.target_spp, 1..=4096)
                    .logarithmic(true)
                    .text("target spp"),
            );
            note("pt.target_spp", &r);
            let mut timed = s.target_seconds.is_some();
            let r = ui.checkbox(&mut timed, "time target");
            note("pt.target_time_on", &r);
            if timed {
                let mut t = s.target_seconds.unwrap_or(10.0);
                ui.add(
                    egui::Slider::new(&mut t, 0.5..=3600.0)
                        .logarithmic(true)
                        .suffix(" s")
                        .text("target time"),
                );
                s.target_seconds = Some(t);
            } else {
                s.target_seconds = None;
            }
            let r = ui.checkbox(&mut s.svgf, "SVGF denoiser");
            note("pt.svgf", &r);
            let r = ui.add(egui::Slider::new(&mut s.max_depth, 1..=32).text("max depth"));
            note("pt.max_depth", &r);
            let mut adaptive = s.noise_threshold.is_some();
            let r = ui.checkbox(&mut adaptive, "adaptive sampling");
            note("pt.noise_threshold_on", &r);
            s.noise_threshold = match adaptive {
                false => None,
                true => {
                    let mut t = s.noise_threshold.unwrap_or(0.02);
                    // Not clamped: a script's threshold outside the slider's range stays.
                    let r = ui.add(
                        egui::Slider::new(&mut t, 0.002..=0.2)
                            .logarithmic(true)
                            .clamping(egui::SliderClamping::Never)
                            .text("noise threshold"),
                    );
                    note("pt.noise_threshold", &r);
                    Some(t)
                }
            };
            let r = egui::ComboBox::from_label("light sampler")
                .selected_text(s.light_sampler.name())
                .show_ui(ui, |ui| {
                    for l in [
                        LightSampler::Bvh,
                        LightSampler::Power,
                        LightSampler::Uniform,
                    ] {
                        ui.selectable_value(&mut s.light_sampler, l, l.name());
                    }
                })
                .response;
            note("pt.light_sampler", &r);
            let mut clamp = s.clamp.is_some();
            let r = ui.checkbox(&mut clamp, "firefly clamp");
            note("pt.clamp_on", &r);
            if clamp {
                let mut c = s.clamp.unwrap_or(10.0);
                ui.add(
                    egui::Slider::new(&mut c, 0.1..=100.0)
                        .logarithmic(true)
                        .text("clamp"),
                );
                s.clamp = Some(c);
            } else {
                s.clamp = None;
            }
            let r = ui.add(egui::Slider::new(&mut s.env_strength, 0.0..=10.0).text("environment"));
            note("pt.env_strength", &r);
            let r = ui.add(
                egui::Slider::new(&mut s.env_rotation_deg, -180.0..=180.0).text("env rotation"),
            );
            note("pt.env_rotation", &r);
            ui.label(format!("backend: {}", app.backend_name()));
        });
}

fn ao_section(ui: &mut egui::Ui, app: &mut App, note: &mut Note<'_>) {
    egui::CollapsingHeader::new("Ambient occlusion")
        .default_open(true)
        .show(ui, |ui| {
            let s = &mut app.settings;
            let mut unlimited = s.ao_radius.is_none();
            ui.checkbox(&mut unlimited, "unlimited radius");
            if unlimited {
                s.ao_radius = None;
            } else {
                let mut r = s.ao_radius.unwrap_or(1.0);
                let resp = ui.add(
                    egui::Slider::new(&mut r, 0.01..=100.0)
                        .logarithmic(true)
                        .text("radius"),
                );
                note("ao.radius", &resp);
                s.ao_radius = Some(r);
            }
            let r = ui.add(egui::Slider::new(&mut s.ao_rays, 1..=16).text("rays"));
            note("ao.rays", &r);
            let r = ui.checkbox(&mut s.ao_half_res, "half resolution");
            note("ao.half_res", &r);
            let r = ui.checkbox(&mut s.ao_interleave, "interleaved");
            note("ao.interleave", &r);
            ui.horizontal(|ui| {
                ui.label("filter");
                for f in [AoFilter::Off, AoFilter::Temporal, AoFilter::Full] {
                    let r = ui.radio_value(&mut s.ao_filter, f, f.to_string());
                    note(&format!("ao.filter.{f}"), &r);
                }
            });
            let r = ui
                .add(egui::Slider::new(&mut s.ao_atrous_iterations, 0..=6).text("A-Trous passes"));
            note("ao.atrous_iterations", &r);
        });
}

fn stats_section(ui: &mut egui::Ui, app: &mut App) {
    egui::CollapsingHeader::new("Stats")
        .default_open(true)
        .show(ui, |ui| {
            let st = &app.stats;
            ui.label(format!(
                "frame {:.1} ms (UI {:.2} ms)",
                st.frame_ms, st.ui_ms
            ));
            ui.label(format!("render {:.1} ms", st.render_ms));
            ui.label(format!("{} spp / frames", st.spp));
            if st.samples_per_second > 0.0 {
                ui.label(format!("{:.2} Msamples/s", st.samples_per_second / 1e6));
            }
            ui.label(format!("{:.2} Mrays/s", st.rays_per_second / 1e6));
            ui.label(format!("GPU memory {:.1} MiB", st.gpu_memory_mib));
            if !st.pass_times.is_empty() {
                ui.label(format!("GPU {:.2} ms a frame:", st.gpu_frame_ms));
                for (pass, ms) in &st.pass_times {
                    ui.label(format!("  {pass}: {ms:.2} ms"));
                }
            }
        });
}

fn scene_section(ui: &mut egui::Ui, app: &mut App, requests: &mut UiRequests, note: &mut Note<'_>) {
    egui::CollapsingHeader::new("Scene")
        .default_open(true)
        .show(ui, |ui| {
            let i = &app.info;
            ui.label(format!("{} ({})", i.name, i.source));
            ui.label(format!(
                "{} meshes, {} instances, {} triangles",
                i.meshes, i.instances, i.triangles
            ));
            ui.label(format!(
                "{} materials, {} textures, {} lights",
                i.materials, i.textures, i.lights
            ));
            if !i.extensions.is_empty() {
                // What the file asks for and what vkrt ignores: a glass exported from Blender
                // that renders as plastic should say why.
                ui.label("glTF extensions used:");
                for (name, read) in &i.extensions {
                    ui.label(if *read {
                        format!("  {name}")
                    } else {
                        format!("  {name} (not supported: ignored)")
                    });
                }
            }
            let cameras = i.cameras.clone();
            for (k, name) in cameras.iter().enumerate() {
                if ui.button(format!("camera: {name}")).clicked() {
                    requests.camera = Some(k);
                }
            }
            ui.separator();
            ui.label("open (.gltf, .glb or a built-in name; or drop a file)");
            let r = ui.text_edit_singleline(&mut app.open_path);
            note("open.path", &r);
            let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            let b = ui.button("Open");
            note("open", &b);
            if (b.clicked() || enter) && !app.open_path.is_empty() {
                requests.open = Some(app.open_path.clone());
            }
            ui.separator();
            ui.label("screenshot (PNG of the view, EXR of the linear image)");
            let r = ui.checkbox(
                &mut app.settings.screenshot_denoise,
                "denoise the EXR (Open Image Denoise)",
            );
            note("screenshot.denoise", &r);
            let r = ui.text_edit_singleline(&mut app.screenshot_path);
            note("screenshot.path", &r);
            let b = ui.button("Save screenshot");
            note("screenshot", &b);
            if b.clicked() {
                requests.screenshot = Some(app.screenshot_path.clone());
            }
            for m in &app.messages {
                ui.small(m);
            }
        });
}

pub fn view_label(v: View) -> &'static str {
    match v {
        View::PathTraced => "path tracer",
        View::SvgfVariance => "path tracer: SVGF variance",
        View::SvgfHistory => "path tracer: SVGF history length",
        View::Noise => "path tracer: relative error (false colour)",
        View::Ao => "ambient occlusion",
        View::Normal => "G-buffer normal",
        View::Depth => "G-buffer depth",
        View::Velocity => "G-buffer velocity",
        View::Albedo => "G-buffer albedo",
        View::AoRaw => "AO: raw rays",
        View::AoTemporal => "AO: temporal",
        View::AoSpatial => "AO: spatial",
    }
}
