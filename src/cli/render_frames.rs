//! `vkrt render --frames A..B --fps F`: an animation as an image sequence, frame f posed at
//! `--time f / F` and rendered as a still of its own (each frame is a whole `vkrt render`, so
//! every check, output and interruption rule of a still applies to it), to the outputs numbered
//! as `--camera all` numbers them: `-o out/walk.exr` writes out/walk.0010.exr for frame 10.

use super::args::RenderArgs;
use super::render_pt::numbered;
use super::usage;

/// Frames A..B (A included, B not), as `--samples` counts.
fn parse_frames(text: &str) -> anyhow::Result<std::ops::Range<u32>> {
    let bad = || {
        usage(format!(
            "--frames {text}: expected A..B with whole numbers A < B"
        ))
    };
    let (a, b) = text.split_once("..").ok_or_else(bad)?;
    let (a, b): (u32, u32) = (a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?);
    if a >= b {
        return Err(bad());
    }
    Ok(a..b)
}

pub fn run(args: &RenderArgs, frames: &str, fps: f32) -> anyhow::Result<()> {
    let range = parse_frames(frames)?;
    if !(fps.is_finite() && fps > 0.0) {
        return Err(usage(format!("--fps {fps}: must be a positive number")));
    }
    if args.scene.time.is_some() {
        return Err(usage("--time and --frames: each frame has its own time"));
    }
    if args.scene.camera.as_deref() == Some("all") {
        return Err(usage(
            "--camera all and --frames: one numbered sequence at a time",
        ));
    }
    let outputs = super::render::outputs(args);
    for frame in range {
        // In f64 as vkrt-slurm's awk computes it, so both give a frame the same time.
        let time = (frame as f64 / fps as f64) as f32;
        let mut still = args.clone();
        still.frames = None;
        still.fps = None;
        still.scene.time = Some(time);
        still.outputs = outputs
            .iter()
            .map(|p| numbered(p, frame as usize))
            .collect();
        println!("vkrt: frame {frame} at {time:.4} s");
        super::render::run(still)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_ranges_are_half_open_and_checked() {
        assert_eq!(parse_frames("3..5").unwrap(), 3..5);
        for bad in ["5..5", "a..b", "3", "-1..2", "6..5"] {
            assert!(parse_frames(bad).is_err(), "{bad}");
        }
    }
}
