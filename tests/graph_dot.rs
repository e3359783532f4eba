//! `Plan::to_dot` output parses as DOT and has the structure of the plan: one cluster per
//! level holding its passes (and the barrier batch before it), culled passes apart, every
//! resource a node, every edge between declared nodes. A small parser for the DOT grammar
//! (statements, attribute lists, subgraphs, quoted strings) keeps the test free of graphviz.

use ash::vk;
use std::collections::{BTreeMap, BTreeSet};
use vkrt::graph::*;

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Id(String),
    Sym(char),
    Arrow,
}

fn lex(s: &str) -> Vec<Tok> {
    let c: Vec<char> = s.chars().collect();
    let mut i = 0;
    let mut out = Vec::new();
    while i < c.len() {
        match c[i] {
            ch if ch.is_whitespace() => i += 1,
            '"' => {
                let mut v = String::new();
                i += 1;
                loop {
                    assert!(i < c.len(), "unterminated string");
                    match c[i] {
                        '\\' => {
                            v.push(c[i]);
                            v.push(c[i + 1]);
                            i += 2;
                        }
                        '"' => {
                            i += 1;
                            break;
                        }
                        ch => {
                            v.push(ch);
                            i += 1;
                        }
                    }
                }
                out.push(Tok::Id(v));
            }
            '-' if c.get(i + 1) == Some(&'>') => {
                out.push(Tok::Arrow);
                i += 2;
            }
            ch if ch.is_alphanumeric() || ch == '_' || ch == '.' || ch == '#' => {
                let start = i;
                while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_' || c[i] == '.') {
                    i += 1;
                }
                assert!(i > start, "bad character {ch:?}");
                out.push(Tok::Id(c[start..i].iter().collect()));
            }
            ch @ ('{' | '}' | '[' | ']' | '=' | ';' | ',') => {
                out.push(Tok::Sym(ch));
                i += 1;
            }
            ch => panic!("unexpected character {ch:?} in DOT"),
        }
    }
    out
}

#[derive(Default, Debug)]
struct Dot {
    /// node -> (attributes, enclosing cluster)
    nodes: BTreeMap<String, (BTreeMap<String, String>, Option<String>)>,
    edges: Vec<(String, String, BTreeMap<String, String>)>,
    clusters: BTreeMap<String, BTreeMap<String, String>>,
}

struct Parser {
    t: Vec<Tok>,
    i: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.t.get(self.i)
    }
    fn id(&mut self) -> String {
        match self.t.get(self.i).cloned() {
            Some(Tok::Id(s)) => {
                self.i += 1;
                s
            }
            t => panic!("expected an identifier, found {t:?}"),
        }
    }
    fn sym(&mut self, c: char) {
        assert_eq!(self.t.get(self.i), Some(&Tok::Sym(c)));
        self.i += 1;
    }
    fn attrs(&mut self) -> BTreeMap<String, String> {
        let mut a = BTreeMap::new();
        if self.peek() == Some(&Tok::Sym('[')) {
            self.i += 1;
            while self.peek() != Some(&Tok::Sym(']')) {
                let k = self.id();
                self.sym('=');
                let v = self.id();
                a.insert(k, v);
                if matches!(self.peek(), Some(Tok::Sym(',')) | Some(Tok::Sym(';'))) {
                    self.i += 1;
                }
            }
            self.i += 1;
        }
        a
    }
    fn block(&mut self, dot: &mut Dot, cluster: Option<String>) {
        self.sym('{');
        while self.peek() != Some(&Tok::Sym('}')) {
            let first = self.id();
            if first == "subgraph" {
                let name = self.id();
                dot.clusters.insert(name.clone(), BTreeMap::new());
                self.block(dot, Some(name));
            } else if ["node", "edge", "graph"].contains(&first.as_str()) {
                self.attrs();
            } else if self.peek() == Some(&Tok::Sym('=')) {
                self.i += 1;
                let v = self.id();
                if let Some(c) = &cluster {
                    dot.clusters.get_mut(c).unwrap().insert(first, v);
                }
            } else if self.peek() == Some(&Tok::Arrow) {
                self.i += 1;
                let to = self.id();
                let a = self.attrs();
                dot.edges.push((first, to, a));
            } else {
                let a = self.attrs();
                assert!(
                    dot.nodes
                        .insert(first.clone(), (a, cluster.clone()))
                        .is_none(),
                    "node {first} twice"
                );
            }
            if self.peek() == Some(&Tok::Sym(';')) {
                self.i += 1;
            }
        }
        self.sym('}');
    }
}

fn parse(text: &str) -> Dot {
    let mut p = Parser { t: lex(text), i: 0 };
    assert_eq!(p.id(), "digraph");
    let _name = p.id();
    let mut dot = Dot::default();
    p.block(&mut dot, None);
    assert_eq!(p.i, p.t.len(), "trailing tokens");
    dot
}

/// The frame of the path tracer with a denoiser, plus a dead debug pass, as a technique would
/// declare it.
fn frame() -> (Graph, Plan) {
    let mut g = Graph::new();
    let desc = ImageDesc::new_2d(1280, 720, vk::Format::R16G16B16A16_SFLOAT);
    let noisy = g.transient_image("noisy", desc);
    let albedo = g.transient_image("albedo \"base\" colour", desc);
    let filtered = g.transient_image("filtered", desc);
    let debug = g.transient_image("debug", desc);
    let hist = g.history("accum", desc, &HistoryState::first_frame());
    let tlas = g.import_accel(
        "tlas",
        ImportedBuffer {
            size: 0,
            initial: ResourceState::default(),
            final_state: None,
        },
    );
    let swap = g.import_image(
        "swapchain",
        ImportedImage {
            desc: ImageDesc::new_2d(1280, 720, vk::Format::B8G8R8A8_UNORM),
            initial: ResourceState::acquired(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT),
            final_state: Some(FinalState {
                layout: vk::ImageLayout::PRESENT_SRC_KHR,
                sync: Sync::NONE,
            }),
        },
    );
    g.pass("trace", PassKind::RayTracing)
        .accel(tlas, Access::AccelerationStructureRead)
        .image(noisy, Access::StorageWrite)
        .image(albedo, Access::StorageWrite);
    g.pass("temporal", PassKind::Compute)
        .image(noisy, Access::SampledRead)
        .image(hist.previous, Access::SampledRead)
        .image(hist.current, Access::StorageWrite);
    g.pass("atrous", PassKind::Compute)
        .image(hist.current, Access::SampledRead)
        .image(albedo, Access::SampledRead)
        .image(filtered, Access::StorageWrite);
    g.pass("debug view", PassKind::Compute)
        .image(noisy, Access::StorageRead)
        .image(debug, Access::StorageWrite);
    g.pass("tonemap", PassKind::Graphics)
        .image(filtered, Access::SampledRead)
        .image(swap, Access::ColorAttachment);
    let plan = g
        .compile(CompileOptions::default(), estimate_requirement)
        .unwrap();
    (g, plan)
}

#[test]
fn dot_output_parses_and_mirrors_the_plan() {
    let (_, plan) = frame();
    let text = plan.to_dot();
    let dot = parse(&text);
    // One cluster per level, with exactly that level's passes in it.
    for (l, passes) in plan.levels.iter().enumerate() {
        let cluster = format!("cluster_level_{l}");
        assert_eq!(dot.clusters[&cluster]["label"], format!("level {l}"));
        let inside: BTreeSet<String> = dot
            .nodes
            .iter()
            .filter(|(n, (_, c))| n.starts_with("pass_") && c.as_deref() == Some(cluster.as_str()))
            .map(|(n, _)| n.clone())
            .collect();
        let expect: BTreeSet<String> = passes.iter().map(|p| format!("pass_{}", p.0)).collect();
        assert_eq!(inside, expect);
        let batch = format!("barriers_{l}");
        assert_eq!(
            dot.nodes.get(&batch).map(|(_, c)| c.clone()),
            (!plan.batches[l].is_empty()).then_some(Some(cluster.clone()))
        );
    }
    // The culled pass sits in its own cluster.
    let debug = plan.pass_id("debug view").unwrap();
    assert!(plan.is_culled(debug));
    assert_eq!(
        dot.nodes[&format!("pass_{}", debug.0)].1.as_deref(),
        Some("cluster_culled")
    );
    // The final batch (swapchain to PRESENT_SRC) outside any level.
    let last = format!("barriers_{}", plan.levels.len());
    assert!(dot.nodes[&last].0["label"].contains("PRESENT_SRC_KHR"));
    // Every resource is a node with its lifetime; names are escaped.
    for (r, res) in plan.resources.iter().enumerate() {
        let label = &dot.nodes[&format!("res_{r}")].0["label"];
        match res.lifetime {
            Some(l) => assert!(label.contains(&format!("levels [{}, {}]", l.first, l.last))),
            None => assert!(label.contains("unused")),
        }
    }
    assert!(text.contains("albedo \\\"base\\\" colour"));
    // Edges join declared nodes: writes pass -> resource, reads resource -> pass.
    let mut uses = 0;
    for (from, to, attrs) in &dot.edges {
        assert!(
            dot.nodes.contains_key(from) && dot.nodes.contains_key(to),
            "{from} -> {to}"
        );
        assert!(attrs.contains_key("label"));
        assert!(
            (from.starts_with("pass_") && to.starts_with("res_"))
                || (from.starts_with("res_") && to.starts_with("pass_"))
        );
        uses += 1;
    }
    assert_eq!(
        uses,
        plan.passes.iter().map(|p| p.uses.len()).sum::<usize>()
    );
    assert!(dot.nodes.contains_key("memory"));
    // A level barrier lists the transition and the masks.
    let b1 = &dot.nodes["barriers_1"].0["label"];
    assert!(
        b1.contains("noisy: GENERAL -> SHADER_READ_ONLY_OPTIMAL"),
        "{b1}"
    );
    assert!(
        b1.contains(
            "RAY_TRACING_SHADER_KHR / SHADER_STORAGE_WRITE -> COMPUTE_SHADER / SHADER_SAMPLED_READ"
        ),
        "{b1}"
    );
}

/// Writes the example to a file (and a PNG when graphviz is installed) for a person to look at;
/// never fails for want of graphviz.
#[test]
fn dot_file_renders_when_graphviz_is_installed() {
    let (_, plan) = frame();
    let dir = std::env::temp_dir().join("vkrt-graph-dot");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("frame.dot");
    plan.write_dot(&path).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), plan.to_dot());
    if let Ok(out) = std::process::Command::new("dot")
        .arg("-Tpng")
        .arg(&path)
        .arg("-o")
        .arg(dir.join("frame.png"))
        .output()
    {
        assert!(
            out.status.success(),
            "dot rejected the file: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
