//! The frame runtime's long-lived images and host buffers (render/runtime.rs): history pairs
//! swap every frame and `previous` holds exactly what the last frame wrote to `current`; a
//! persistent image keeps its contents across frames and is remade when its description
//! changes; a frame's host buffer is read without waiting only once the frame is known done, and
//! never after a later frame of its slot wrote over it. Frames in flight: 2, under validation
//! with synchronization validation.

use crate::common;

use ash::vk;
use std::sync::Arc;
use vkrt::graph::ImageDesc;
use vkrt::render::runtime::{FrameRuntime, HostKey};
use vkrt::render::SceneGpu;

fn runtime(ctx: &Arc<vkrt::gpu::Context>) -> FrameRuntime {
    let scene = vkrt::scene::builtin::cornell_box();
    let gpu = Arc::new(SceneGpu::upload(ctx, &scene).expect("upload"));
    FrameRuntime::new(ctx, gpu, 2, "test").expect("runtime")
}

const USAGE: vk::ImageUsageFlags = vk::ImageUsageFlags::from_raw(
    vk::ImageUsageFlags::STORAGE.as_raw()
        | vk::ImageUsageFlags::TRANSFER_SRC.as_raw()
        | vk::ImageUsageFlags::TRANSFER_DST.as_raw(),
);

fn desc(size: u32) -> ImageDesc {
    ImageDesc::new_2d(size, size, vk::Format::R32G32B32A32_SFLOAT)
}

const PREVIOUS: HostKey<f32> = HostKey::new("previous");
const P: HostKey<f32> = HostKey::new("p");
const P8: HostKey<f32> = HostKey::new("p8");
const OUT: HostKey<f32> = HostKey::new("out");

#[test]
fn history_pairs_swap_and_previous_holds_what_the_last_frame_wrote() {
    let Some(gpu) = common::gpu("history_pairs_swap_and_previous_holds_what_the_last_frame_wrote")
    else {
        return;
    };
    let mut rt = runtime(&gpu.ctx);
    let mut seen = Vec::new();
    for k in 0..5u32 {
        let mut frame = rt.begin().unwrap();
        let pair = frame.history("h", desc(4), USAGE).unwrap();
        frame
            .graph()
            .clear_image("write current", pair.current, [k as f32, 0.0, 0.0, 1.0]);
        // The runtime says whether `previous` holds a frame's output: not before the first.
        assert_eq!(pair.valid, k > 0, "frame {k}");
        let read = frame
            .read_back("read previous", PREVIOUS, pair.previous)
            .unwrap();
        frame.submit().unwrap();
        assert_eq!(rt.history_frames("h"), k as u64 + 1);
        if k > 0 {
            let texels = rt.read(&read).unwrap();
            assert_eq!(texels.len(), 4 * 4 * 4);
            assert!(texels.chunks_exact(4).all(|t| t == texels[..4].as_ref()));
            seen.push(texels[0]);
        }
    }
    // Frame k reads what frame k - 1 wrote: the pair swapped every frame.
    assert_eq!(seen, [0.0, 1.0, 2.0, 3.0]);
    gpu.assert_no_validation_messages();
}

#[test]
fn a_persistent_image_keeps_its_contents_and_is_remade_when_its_description_changes() {
    let Some(gpu) = common::gpu(
        "a_persistent_image_keeps_its_contents_and_is_remade_when_its_description_changes",
    ) else {
        return;
    };
    let mut rt = runtime(&gpu.ctx);
    let mut frame = rt.begin().unwrap();
    let p = frame.persistent_image("p", desc(4), USAGE).unwrap();
    frame.graph().clear_image("fill", p, [0.25, 0.5, 0.75, 1.0]);
    frame.submit().unwrap();
    // Two frames later (the other slot in between), it still holds the clear.
    let mut last = None;
    for _ in 0..2 {
        let mut frame = rt.begin().unwrap();
        let p = frame.persistent_image("p", desc(4), USAGE).unwrap();
        last = Some(frame.read_back("read", P, p).unwrap());
        frame.submit().unwrap();
        // Imported in the state the last frame left it in: no barrier treats it as UNDEFINED
        // (which would let the driver discard the contents; lavapipe happens to keep them).
        let plan = rt.last_plan().expect("a plan");
        let from_undefined = plan
            .batches
            .iter()
            .flat_map(|b| &b.images)
            .filter(|b| plan.resources[b.resource.0 as usize].name == "p")
            .any(|b| b.old_layout == vk::ImageLayout::UNDEFINED);
        assert!(
            !from_undefined,
            "the persistent image lost its state between frames"
        );
    }
    let texels = rt.read(&last.expect("read")).unwrap();
    assert!(
        texels.chunks_exact(4).all(|t| t == [0.25, 0.5, 0.75, 1.0]),
        "{texels:?}"
    );
    // A new size is a new image, which starts undefined and is cleared again.
    let mut frame = rt.begin().unwrap();
    let p = frame.persistent_image("p", desc(8), USAGE).unwrap();
    frame.graph().clear_image("fill", p, [1.0; 4]);
    let read = frame.read_back("read", P8, p).unwrap();
    frame.submit().unwrap();
    let texels = rt.read(&read).unwrap();
    assert_eq!(texels.len(), 8 * 8 * 4);
    assert!(texels.iter().all(|&v| v == 1.0));
    gpu.assert_no_validation_messages();
}

#[test]
fn a_host_buffer_is_read_without_waiting_only_when_its_frame_is_done_and_not_overwritten() {
    let Some(gpu) = common::gpu(
        "a_host_buffer_is_read_without_waiting_only_when_its_frame_is_done_and_not_overwritten",
    ) else {
        return;
    };
    let mut rt = runtime(&gpu.ctx);
    let submit = |rt: &mut FrameRuntime, value: f32| {
        let mut frame = rt.begin().unwrap();
        let p = frame.persistent_image("p", desc(2), USAGE).unwrap();
        frame.graph().clear_image("fill", p, [value; 4]);
        let read = frame.read_back("read", OUT, p).unwrap();
        frame.submit().unwrap();
        read
    };
    let first = submit(&mut rt, 3.0);
    // Not known complete: nothing waited for it yet.
    assert!(rt.try_read(&first).unwrap().is_none());
    rt.wait(first.frame()).unwrap();
    let texels = rt.try_read(&first).unwrap().expect("done");
    assert!(texels.iter().all(|&v| v == 3.0));
    // Two frames later the slot's buffer holds the newer frame: the old one is gone.
    submit(&mut rt, 4.0);
    let third = submit(&mut rt, 5.0);
    rt.wait(third.frame()).unwrap();
    assert!(rt.try_read(&first).unwrap().is_none());
    // Waiting reads are refused too: the handle's frame was written over.
    assert!(rt.read(&first).is_err());
    let texels = rt.try_read(&third).unwrap().expect("done");
    assert!(texels.iter().all(|&v| v == 5.0));
    gpu.assert_no_validation_messages();
}

/// Copies declared as passes of their own beside a storage read of the same image (a display
/// pass reading what one copy reads, a second copy of the display pass's output): the level the
/// first copy shares with the storage read holds the image in one layout both can use.
#[test]
fn a_copy_beside_a_storage_read_of_the_same_image_is_valid() {
    let Some(gpu) = common::gpu("a_copy_beside_a_storage_read_of_the_same_image_is_valid") else {
        return;
    };
    use vkrt::render::techniques::display::{Curve, Display, Keep};
    const PICTURE: HostKey<u8> = HostKey::new("picture");
    let mut rt = runtime(&gpu.ctx);
    let display = Display::new(&gpu.ctx).expect("display");
    let mut frame = rt.begin().unwrap();
    let p = frame.persistent_image("p", desc(4), USAGE).unwrap();
    frame.graph().clear_image("fill", p, [0.25, 0.5, 1.0, 1.0]);
    let picture = display
        .add_pass(&mut frame, "display", p, Curve::Srgb, Keep::No)
        .unwrap();
    let linear = frame.read_back("read linear", P, p).unwrap();
    let shown = frame.read_back("read picture", PICTURE, picture).unwrap();
    frame.submit().unwrap();
    let linear = rt.read(&linear).unwrap();
    let shown = rt.read(&shown).unwrap();
    assert!(linear.chunks_exact(4).all(|t| t == [0.25, 0.5, 1.0, 1.0]));
    assert!(
        shown.chunks_exact(4).all(|t| t[2] == 255 && t[3] == 255),
        "{shown:?}"
    );
    rt.wait_all().unwrap();
    gpu.assert_no_validation_messages();
}
