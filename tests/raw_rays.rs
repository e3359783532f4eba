//! `vkrt bench --raw-rays` (render/techniques/pathtrace/raw_rays.rs): the bare replay traces exactly the rays the
//! path tracer traced. On each backend, over a few samples of the Cornell box: the replay's ray
//! count equals the path tracer's (a log that missed the shadow rays, or a replay that stopped
//! early, would not), some of them hit and some miss (the box is open towards the camera), and
//! both passes were timed. With eight samples per dispatch the log holds eight paths per pixel
//! and the replay traces them all: more than one sample's capacity (48 rays), so a log that
//! did not grow with the samples per dispatch would drop rays (seen failing).

use crate::common;

use common::{gpu, settings};
use std::sync::Arc;
use vkrt::render::{Backend, SceneGpu};
use vkrt::scene::builtin::cornell_box;
use vkrt::session::raw_rays::RawRayBench;

#[test]
fn the_replay_traces_the_path_tracers_own_rays() {
    let Some(t) = gpu("the_replay_traces_the_path_tracers_own_rays") else {
        return;
    };
    let scene = cornell_box();
    let scene_gpu = Arc::new(SceneGpu::upload(&t.ctx, &scene).expect("scene upload"));
    for backend in [Backend::Query, Backend::Pipeline] {
        if let Err(e) = backend.resolve(&t.ctx) {
            common::strict::skip_or_fail(
                &format!(
                    "the_replay_traces_the_path_tracers_own_rays ({})",
                    backend.name()
                ),
                &format!("the device lacks this backend: {e}"),
            );
            continue;
        }
        for per_dispatch in [1, 8] {
            let mut s = settings(24, 20, 32, 5);
            s.backend = backend;
            s.samples_per_dispatch = per_dispatch;
            let mut bench = RawRayBench::new(&t.ctx, scene_gpu.clone(), &scene.camera, s)
                .expect("raw-ray bench");
            let r = bench.measure(3).expect("measure");
            println!("{} x{per_dispatch}: {r:?}", backend.name());
            let samples = 3 * per_dispatch;
            assert_eq!(r.samples, samples);
            // Camera rays alone are one per pixel and sample; NEE and bounces add more.
            assert!(r.path_rays > 2 * 24 * 20 * samples as u64, "{r:?}");
            assert_eq!(
                r.raw_rays,
                r.path_rays,
                "{} x{per_dispatch}: the replay traced other rays",
                backend.name()
            );
            assert!(r.raw_hits > 0 && r.raw_hits < r.raw_rays, "{r:?}");
            assert!(r.path_seconds > 0.0 && r.raw_seconds > 0.0, "{r:?}");
        }
    }
}
