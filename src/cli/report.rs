//! What `render` and `bench` print about a run: rates, the graph's frame report, pass times.

/// Millions of `count` per second.
pub fn mega_rate(count: f64, secs: f64) -> f64 {
    count / secs.max(1e-9) / 1e6
}

/// One executed frame in words: passes, levels, barriers, transient memory.
pub fn frame_summary(r: &vkrt::graph::FrameReport) -> String {
    let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
    format!(
        "{} passes in {} levels, {} barrier calls ({} image + {} memory barriers), {} descriptor sets; \
         transient memory {:.2} MiB with aliasing, {:.2} MiB without ({:.2} MiB with neither reuse nor aliasing)",
        r.passes,
        r.levels,
        r.barrier_calls,
        r.image_barriers,
        r.memory_barriers,
        r.descriptor_sets,
        mib(r.memory.allocated),
        mib(r.memory.physical),
        mib(r.memory.unshared),
    )
}

/// `name ms, ...` of a frame's passes and its total (timestamp queries).
pub fn pass_summary(times: &vkrt::graph::PassTimes) -> String {
    let passes: Vec<String> = times
        .passes
        .iter()
        .map(|(name, ms)| format!("{name} {ms:.2} ms"))
        .collect();
    format!("{:.2} ms ({})", times.total_ms, passes.join(", "))
}
