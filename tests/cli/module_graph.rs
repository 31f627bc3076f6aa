//! Modules depend on each other one way, at every level of every crate of the workspace.
//!
//! Each source file is a module (`a/b.rs` and `a/b/mod.rs` are `a::b`). A path in its code
//! (`crate::…`, `super::…`, `self::…`, or a child module's name) names the deepest module it
//! reaches, following `pub use` re-exports to where an item is defined. Two modules that
//! are not each other's ancestor meet under their nearest common parent: the edge is
//! between the two children of that parent that hold them. No parent may have a circle
//! among its children (a loader that imports its placement code, which imports the
//! loader's types back, makes both impossible to read or change alone). A module's own
//! `#[cfg(test)]` code is left out: it tests its own module. Crates themselves are kept
//! acyclic by Cargo.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type ModPath = Vec<String>;

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file under `src` (empty for the crate root).
fn module_of(src: &Path, file: &Path) -> ModPath {
    let rel = file.strip_prefix(src).unwrap();
    let mut parts: Vec<String> = rel.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
    let last = parts.pop().unwrap();
    let stem = last.strip_suffix(".rs").unwrap_or(&last).to_string();
    if !(stem == "mod" || (parts.is_empty() && (stem == "lib" || stem == "main"))) {
        parts.push(stem);
    }
    parts
}

/// The code of a file without comments, string literals and its `#[cfg(test)]` tail.
fn code_of(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    let mut out = String::with_capacity(text.len());
    let b: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < b.len() {
        if b[i] == '/' && b.get(i + 1) == Some(&'/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if b[i] == '/' && b.get(i + 1) == Some(&'*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == '*' && b[i + 1] == '/') {
                i += 1;
            }
            i += 2;
        } else if b[i] == '"' {
            i += 1;
            while i < b.len() && b[i] != '"' {
                i += if b[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == '\'' && b.get(i + 2) == Some(&'\'') {
            i += 3;
        } else if b[i] == '\'' && b.get(i + 1) == Some(&'\\') {
            i += 3;
            while i < b.len() && b[i] != '\'' {
                i += 1;
            }
            i += 1;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The paths of a use tree or path expression starting at `s` (`a::b::{c, d::e}` gives
/// `a::b::c` and `a::b::d::e`), with the prefix already read.
fn tree_paths(s: &str, prefix: &[String], out: &mut Vec<ModPath>) -> usize {
    let c: Vec<char> = s.chars().collect();
    let mut i = 0;
    let mut path = prefix.to_vec();
    loop {
        while i < c.len() && c[i].is_whitespace() {
            i += 1;
        }
        if i < c.len() && c[i] == '{' {
            i += 1;
            loop {
                let rest: String = c[i..].iter().collect();
                i += tree_paths(&rest, &path, out);
                while i < c.len() && c[i].is_whitespace() {
                    i += 1;
                }
                match c.get(i) {
                    Some(',') => i += 1,
                    Some('}') => {
                        i += 1;
                        return i;
                    }
                    _ => return i,
                }
                while i < c.len() && c[i].is_whitespace() {
                    i += 1;
                }
                if c.get(i) == Some(&'}') {
                    return i + 1;
                }
            }
        }
        let start = i;
        while i < c.len() && is_ident(c[i]) {
            i += 1;
        }
        if i > start {
            path.push(c[start..i].iter().collect());
        }
        if c.get(i) == Some(&':') && c.get(i + 1) == Some(&':') {
            i += 2;
            continue;
        }
        out.push(path);
        return i;
    }
}

/// Every path in `code` written from this module: `crate::`, `super::`, `self::` or a
/// child module's name, made absolute.
fn paths_in(code: &str, module: &ModPath, children: &BTreeSet<String>) -> Vec<ModPath> {
    let mut out = Vec::new();
    let c: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < c.len() {
        if !is_ident(c[i]) || (i > 0 && (is_ident(c[i - 1]) || c[i - 1] == ':')) {
            i += 1;
            continue;
        }
        let start = i;
        while i < c.len() && is_ident(c[i]) {
            i += 1;
        }
        if !(c.get(i) == Some(&':') && c.get(i + 1) == Some(&':')) {
            continue;
        }
        let word: String = c[start..i].iter().collect();
        let base: Option<ModPath> = match word.as_str() {
            "crate" => Some(Vec::new()),
            "self" => Some(module.clone()),
            "super" => {
                let mut m = module.clone();
                let mut j = i;
                m.pop();
                // `super::super::`
                while c[j + 2..].iter().collect::<String>().starts_with("super::") {
                    m.pop();
                    j += 7;
                }
                i = j;
                Some(m)
            }
            w if children.contains(w) => {
                let mut m = module.clone();
                m.push(w.to_string());
                Some(m)
            }
            _ => None,
        };
        if let Some(base) = base {
            let rest: String = c[i + 2..].iter().collect();
            i += 2 + tree_paths(&rest, &base, &mut out);
        }
    }
    out
}

/// `pub use` re-exports of a module: name → the path it stands for.
fn reexports(code: &str, module: &ModPath, children: &BTreeSet<String>) -> BTreeMap<String, ModPath> {
    let mut out = BTreeMap::new();
    for stmt in code.split(';') {
        let t = stmt.trim();
        let Some(rest) = t.strip_prefix("pub use ").or_else(|| t.strip_prefix("pub(crate) use ")) else { continue };
        for p in paths_in(rest, module, children) {
            if let Some(last) = p.last() {
                out.insert(last.clone(), p.clone());
            }
        }
        // `pub use child::{…}` written without a prefix is caught above; `pub use x as y` aside.
    }
    out
}

/// The crate's modules and, for each, the modules its code reaches.
fn graph_of(src: &Path) -> BTreeMap<ModPath, BTreeSet<ModPath>> {
    let mut files = Vec::new();
    rs_files(src, &mut files);
    let modules: BTreeSet<ModPath> = files.iter().map(|f| module_of(src, f)).collect();
    let children = |m: &ModPath| -> BTreeSet<String> {
        modules
            .iter()
            .filter(|c| c.len() == m.len() + 1 && c.starts_with(m))
            .map(|c| c.last().unwrap().clone())
            .collect()
    };
    let codes: BTreeMap<ModPath, String> =
        files.iter().map(|f| (module_of(src, f), code_of(&std::fs::read_to_string(f).unwrap()))).collect();
    let exports: BTreeMap<ModPath, BTreeMap<String, ModPath>> =
        codes.iter().map(|(m, code)| (m.clone(), reexports(code, m, &children(m)))).collect();
    // The module a path lands in, following re-exports (a bounded number of hops).
    let resolve = |p: &ModPath| -> ModPath {
        let mut p = p.clone();
        for _ in 0..8 {
            let n = (0..=p.len()).rev().find(|&n| modules.contains(&p[..n])).unwrap_or(0);
            let m = p[..n].to_vec();
            let Some(item) = p.get(n) else { return m };
            match exports.get(&m).and_then(|e| e.get(item)) {
                Some(target) if target != &p[..=n] => {
                    let mut q = target.clone();
                    q.extend_from_slice(&p[n + 1..]);
                    p = q;
                }
                _ => return m,
            }
        }
        p
    };
    let mut graph = BTreeMap::new();
    for (m, code) in &codes {
        let deps: &mut BTreeSet<ModPath> = graph.entry(m.clone()).or_default();
        for p in paths_in(code, m, &children(m)) {
            let t = resolve(&p);
            if &t != m {
                deps.insert(t);
            }
        }
    }
    graph
}

/// The edges between siblings: for `a::b::x → a::c::y`, `b → c` under `a`.
fn sibling_graphs(
    graph: &BTreeMap<ModPath, BTreeSet<ModPath>>,
) -> BTreeMap<ModPath, BTreeMap<String, BTreeSet<String>>> {
    let mut out: BTreeMap<ModPath, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for (from, tos) in graph {
        for to in tos {
            let common = from.iter().zip(to).take_while(|(a, b)| a == b).count();
            if common == from.len() || common == to.len() {
                continue; // an ancestor and its descendant
            }
            out.entry(from[..common].to_vec())
                .or_default()
                .entry(from[common].clone())
                .or_default()
                .insert(to[common].clone());
        }
    }
    out
}

/// A cycle in `graph`, if any, as the modules along it.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in graph.get(n).into_iter().flatten() {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let from = stack.iter().position(|s| s == m).unwrap_or(0);
                    let mut cycle = stack[from..].to_vec();
                    cycle.push(m.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(m, graph, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in graph.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0
            && let Some(c) = visit(n, graph, &mut state, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

/// Every circle in the crate at `src`, one line each.
fn circles_in(src: &Path) -> Vec<String> {
    let graph = graph_of(src);
    assert!(graph.len() > 3, "{}: no modules found", src.display());
    let mut out = Vec::new();
    for (parent, g) in sibling_graphs(&graph) {
        if let Some(c) = find_cycle(&g) {
            let under = if parent.is_empty() { "the crate root".to_string() } else { parent.join("::") };
            out.push(format!("{}: under {under}: {}", src.display(), c.join(" → ")));
        }
    }
    out
}

/// Every crate's `src` in the workspace.
fn crate_sources() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut srcs = vec![root.join("src")];
    for e in std::fs::read_dir(root.join("crates")).unwrap().flatten() {
        if e.path().join("src").is_dir() {
            srcs.push(e.path().join("src"));
        }
    }
    srcs
}

#[test]
fn no_module_has_a_circle_among_its_children() {
    let circles: Vec<String> = crate_sources().iter().flat_map(|s| circles_in(s)).collect();
    assert!(circles.is_empty(), "modules import each other in a circle:\n{}", circles.join("\n"));
}

#[test]
fn a_circle_is_found() {
    let mut g: BTreeMap<ModPath, BTreeSet<ModPath>> = BTreeMap::new();
    let p = |s: &str| -> ModPath { s.split("::").filter(|x| !x.is_empty()).map(String::from).collect() };
    let edge = |g: &mut BTreeMap<ModPath, BTreeSet<ModPath>>, a: &str, b: &str| {
        g.entry(p(a)).or_default().insert(p(b));
    };
    edge(&mut g, "ground::blade", "ground::tile");
    edge(&mut g, "ground", "ground::tile");
    edge(&mut g, "ground::tile", "ground");
    edge(&mut g, "scene_file", "landscape::dem");
    let s = sibling_graphs(&g);
    assert_eq!(find_cycle(&s[&p("ground")]), None);
    assert_eq!(find_cycle(&s[&p("")]), None);
    edge(&mut g, "ground::tile", "ground::blade::seed");
    edge(&mut g, "landscape::dem", "scene_file");
    let s = sibling_graphs(&g);
    assert_eq!(find_cycle(&s[&p("ground")]).map(|c| c.len()), Some(3));
    assert_eq!(find_cycle(&s[&p("")]).map(|c| c.len()), Some(3));
    let children: BTreeSet<String> = ["tile".to_string()].into();
    let code = code_of("use crate::{a, b::{c, d}};\n// crate::z\nlet x = super::e::f(); tile::g(); \"crate::s\"");
    assert_eq!(
        paths_in(&code, &p("m::n"), &children),
        [p("a"), p("b::c"), p("b::d"), p("m::e::f"), p("m::n::tile::g")]
    );
}
