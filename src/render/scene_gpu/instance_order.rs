//! The order the TLAS build takes the scene's instances in, and how local that order is.

use crate::scene::{morton, Scene};

/// The scene's instances in the order the TLAS build takes them: element k is the index in
/// `scene.instances` of the k-th instance built.
pub fn tlas_order(scene: &Scene, order: InstanceOrder) -> Vec<usize> {
    match order {
        InstanceOrder::Morton => morton::morton_order(&scene.instance_centres()),
        InstanceOrder::Input => (0..scene.instances.len()).collect(),
    }
}

/// The mean distance between consecutive instances' centres in the TLAS build's order (world
/// units; 0 for fewer than two instances): the locality that order hands a builder which, like
/// lavapipe's, keeps its input order. `vkrt bench` prints it, so the order's effect is visible
/// apart from the timings.
pub fn tlas_order_spread(scene: &Scene, order: InstanceOrder) -> f64 {
    let centres = scene.instance_centres();
    let built = tlas_order(scene, order);
    let steps = built
        .windows(2)
        .map(|w| f64::from(centres[w[0]].distance(centres[w[1]])));
    let n = built.len().saturating_sub(1);
    if n == 0 {
        0.0
    } else {
        steps.sum::<f64>() / n as f64
    }
}

/// The order of the TLAS build's instances. Lavapipe builds a TLAS in input order, as it does a
/// BLAS (scene/morton.rs): 10^5 scattered instances in scene order traced about 20 times slower
/// than the same instances along a Morton curve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum InstanceOrder {
    /// Along a Morton curve of each instance's world-bounds centre.
    #[default]
    Morton,
    /// As the scene lists them.
    Input,
}
