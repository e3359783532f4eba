//! A small parser for the DOT grammar the graph exporter uses (statements, attribute lists,
//! subgraphs, quoted strings), so tests check `--dump-graph` output without graphviz.
#![allow(dead_code)]

use std::collections::BTreeMap;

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
pub struct Dot {
    /// node -> (attributes, enclosing cluster)
    pub nodes: BTreeMap<String, (BTreeMap<String, String>, Option<String>)>,
    pub edges: Vec<(String, String, BTreeMap<String, String>)>,
    pub clusters: BTreeMap<String, BTreeMap<String, String>>,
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

pub fn parse(text: &str) -> Dot {
    let mut p = Parser { t: lex(text), i: 0 };
    assert_eq!(p.id(), "digraph");
    let _name = p.id();
    let mut dot = Dot::default();
    p.block(&mut dot, None);
    assert_eq!(p.i, p.t.len(), "trailing tokens");
    dot
}
