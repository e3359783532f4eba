//! Graphviz export of a compiled plan: one cluster per level holding its passes and the barrier
//! batch recorded before it, culled passes greyed out in their own cluster, resources as
//! ellipses with lifetime and memory placement, data edges labelled with the access.

use super::access::Sync;
use super::barriers::BarrierBatch;
use super::plan::Plan;
use super::resource::TransientDesc;
use std::fmt::Write;

/// Text inside a double-quoted DOT string.
fn quote(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

fn flags<T: std::fmt::Debug>(f: T) -> String {
    let s = format!("{f:?}");
    if s.is_empty() {
        "NONE".into()
    } else {
        s.replace(" | ", "|")
    }
}

fn sync(s: Sync) -> String {
    format!("{} / {}", flags(s.stage), flags(s.access))
}

impl Plan {
    pub fn to_dot(&self) -> String {
        let mut out = String::new();
        let w = &mut out;
        let _ = writeln!(w, "digraph render_graph {{");
        let _ = writeln!(w, "  rankdir=LR;");
        let _ = writeln!(w, "  node [fontname=\"monospace\", fontsize=10];");
        let _ = writeln!(w, "  edge [fontname=\"monospace\", fontsize=9];");
        for (level, passes) in self.levels.iter().enumerate() {
            let _ = writeln!(w, "  subgraph cluster_level_{level} {{");
            let _ = writeln!(w, "    label=\"level {level}\";");
            let _ = writeln!(w, "    style=rounded;");
            self.batch_node(
                w,
                &format!("barriers_{level}"),
                &format!("before level {level}"),
                &self.batches[level],
            );
            for p in passes {
                let pass = &self.passes[p.0 as usize];
                let root = if pass.root { "\\nroot" } else { "" };
                let _ = writeln!(
                    w,
                    "    pass_{} [shape=box, style=\"rounded,filled\", fillcolor=\"#dde8ff\", label=\"{}\\n{}{root}\"];",
                    p.0,
                    quote(&pass.name),
                    pass.kind.name()
                );
            }
            let _ = writeln!(w, "  }}");
        }
        let culled: Vec<usize> = (0..self.passes.len())
            .filter(|&p| self.passes[p].level.is_none())
            .collect();
        if !culled.is_empty() {
            let _ = writeln!(w, "  subgraph cluster_culled {{");
            let _ = writeln!(w, "    label=\"culled\";");
            let _ = writeln!(w, "    style=dashed;");
            let _ = writeln!(w, "    color=gray;");
            for p in culled {
                let pass = &self.passes[p];
                let _ = writeln!(
                    w,
                    "    pass_{p} [shape=box, style=dashed, fontcolor=gray, label=\"{}\\n{}\"];",
                    quote(&pass.name),
                    pass.kind.name()
                );
            }
            let _ = writeln!(w, "  }}");
        }
        let last = self.levels.len();
        if !self.batches[last].is_empty() {
            self.batch_node(
                w,
                &format!("barriers_{last}"),
                "after the last level",
                &self.batches[last],
            );
        }
        for (r, res) in self.resources.iter().enumerate() {
            let mut label = format!("{}\\n{}", quote(&res.name), res.origin);
            match (res.transient, res.image) {
                (Some(TransientDesc::Buffer(b)), _) => {
                    let _ = write!(label, " buffer {} B", b.size);
                }
                (_, Some(i)) => {
                    let _ = write!(label, " {}x{} {:?}", i.width, i.height, i.format);
                }
                _ => {
                    let _ = write!(label, " {:?}", res.ty);
                }
            }
            match res.lifetime {
                Some(l) => {
                    let _ = write!(label, "\\nlevels [{}, {}]", l.first, l.last);
                }
                None => label.push_str("\\nunused"),
            }
            if let Some(p) = res.physical {
                let phys = &self.physical[p];
                let _ = write!(
                    label,
                    "\\nphysical {p}: memory group {} @ {} ({} B)",
                    phys.group, phys.offset, phys.requirement.size
                );
            }
            let style = if res.lifetime.is_none() {
                ", style=dashed, fontcolor=gray"
            } else if res.transient.is_none() {
                ", style=filled, fillcolor=\"#fff2cc\""
            } else {
                ""
            };
            let _ = writeln!(w, "  res_{r} [shape=ellipse{style}, label=\"{label}\"];");
        }
        for (p, pass) in self.passes.iter().enumerate() {
            let dim = if pass.level.is_none() {
                ", color=gray, fontcolor=gray"
            } else {
                ""
            };
            for u in &pass.uses {
                let access = u
                    .accesses
                    .iter()
                    .map(|a| format!("{a:?}"))
                    .collect::<Vec<_>>()
                    .join("+");
                let r = u.resource.0;
                if u.writes {
                    let _ = writeln!(w, "  pass_{p} -> res_{r} [label=\"{access}\"{dim}];");
                } else {
                    let _ = writeln!(w, "  res_{r} -> pass_{p} [label=\"{access}\"{dim}];");
                }
            }
        }
        let m = &self.memory;
        let _ = writeln!(
            w,
            "  memory [shape=note, label=\"transient memory\\lunshared: {} B\\lafter reuse: {} B\\lallocated: {} B in {} groups\\lsaved: {} B\\l\"];",
            m.unshared,
            m.physical,
            m.allocated,
            self.groups.len(),
            m.saved()
        );
        let _ = writeln!(w, "}}");
        out
    }

    fn batch_node(&self, w: &mut String, id: &str, title: &str, batch: &BarrierBatch) {
        if batch.is_empty() {
            return;
        }
        let mut label = format!("barriers {title}\\l");
        for b in &batch.images {
            let _ = write!(
                label,
                "{}: {:?} -> {:?}\\l  {} -> {}\\l",
                quote(&self.resources[b.resource.0 as usize].name),
                b.old_layout,
                b.new_layout,
                sync(b.src),
                sync(b.dst)
            );
        }
        for b in &batch.buffers {
            let _ = write!(
                label,
                "{}: {} -> {}\\l",
                quote(&self.resources[b.resource.0 as usize].name),
                sync(b.src),
                sync(b.dst)
            );
        }
        let _ = writeln!(
            w,
            "    {id} [shape=note, style=filled, fillcolor=\"#ffe0e0\", label=\"{label}\"];"
        );
    }

    /// Writes `to_dot` to a file (`--dump-graph FILE.dot`).
    pub fn write_dot(&self, path: &std::path::Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_dot())
    }
}
