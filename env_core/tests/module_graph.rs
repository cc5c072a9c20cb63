//! The modules of `env_core` form no cycle: a stage may use the stages before it (and shared
//! definitions), never the other way round. Read from the source: every `crate::…` and
//! `super::…` path outside test modules is an edge to the deepest module it names.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// `sim/step.rs` → `["sim", "step"]`, `sim/mod.rs` → `["sim"]`, `lib.rs` → `[]`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> =
        rel.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib")) {
        parts.pop();
    }
    parts
}

/// The source without comments and without its `#[cfg(test)]` tail.
fn code_of(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// Module paths named after `crate::` or `super::` in `code` (including `{a, b::c}` groups),
/// relative to the crate root.
fn named_paths(text: &str, module: &[String]) -> Vec<Vec<String>> {
    let word = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let mut out = Vec::new();
    let crate_paths = text.match_indices("crate::").map(|(i, _)| (i, "crate"));
    let super_paths = text.match_indices("super::").map(|(i, _)| (i, "super"));
    for (start, kw) in crate_paths.chain(super_paths) {
        if start > 0 && text[..start].chars().next_back().is_some_and(word) {
            continue;
        }
        // `super` is the parent module (a `mod.rs` is the module of its folder, so its
        // parent is one level up).
        let mut base: Vec<String> = if kw == "crate" {
            Vec::new()
        } else {
            module[..module.len().saturating_sub(1)].to_vec()
        };
        let rest = &text[start + kw.len() + 2..];
        let mut segments = Vec::new();
        let mut chars = rest.char_indices().peekable();
        let mut seg = String::new();
        let mut group = None;
        while let Some((i, c)) = chars.next() {
            if word(c) {
                seg.push(c);
            } else if c == ':' && rest[i..].starts_with("::") {
                chars.next();
                segments.push(std::mem::take(&mut seg));
                if rest[i + 2..].starts_with('{') {
                    let end = rest[i + 2..].find('}').map_or(rest.len(), |e| i + 2 + e);
                    group = Some(&rest[i + 3..end]);
                    break;
                }
            } else {
                break;
            }
        }
        if !seg.is_empty() {
            segments.push(seg);
        }
        base.extend(segments);
        out.push(base.clone());
        if let Some(g) = group {
            for item in g.split(',') {
                let first = item.trim().split("::").next().unwrap_or("").trim().to_string();
                if !first.is_empty() {
                    let mut p = base.clone();
                    p.push(first);
                    out.push(p);
                }
            }
        }
    }
    out
}

fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let modules: BTreeMap<Vec<String>, PathBuf> =
        files.iter().map(|f| (module_of(&src, f), f.clone())).collect();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (module, file) in &modules {
        if module.is_empty() {
            continue; // lib.rs re-exports everything
        }
        let code = code_of(&std::fs::read_to_string(file).unwrap());
        let from = module.join("::");
        let targets = edges.entry(from.clone()).or_default();
        for path in named_paths(&code, module) {
            // The deepest module the path names (items below it are its contents).
            let Some(target) =
                (1..=path.len()).rev().map(|k| &path[..k]).find(|p| modules.contains_key(*p))
            else {
                continue;
            };
            let to = target.join("::");
            // A module using its own children (a folder's `mod.rs` re-exporting them), or a
            // child naming its ancestors' re-exports, is structure, not a dependency.
            if to == from || to.starts_with(&format!("{from}::")) || from.starts_with(&to) {
                continue;
            }
            targets.insert(to);
        }
    }
    edges
}

fn find_cycle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(node.to_string(), 1);
        stack.push(node.to_string());
        for next in edges.get(node).into_iter().flatten() {
            match state.get(next.as_str()) {
                Some(1) => {
                    let at = stack.iter().position(|s| s == next).unwrap();
                    let mut cycle = stack[at..].to_vec();
                    cycle.push(next.clone());
                    return Some(cycle);
                }
                Some(_) => {}
                None => {
                    if let Some(c) = visit(next, edges, state, stack) {
                        return Some(c);
                    }
                }
            }
        }
        stack.pop();
        state.insert(node.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for node in edges.keys() {
        if !state.contains_key(node) {
            if let Some(c) = visit(node, edges, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn env_core_has_no_module_cycle() {
    let edges = graph();
    assert!(edges.contains_key("sim::step"), "the source was read: {:?}", edges.keys());
    assert!(
        edges["sim::step"].contains("sim::maps"),
        "the step uses the map set: {:?}",
        edges["sim::step"]
    );
    if let Some(cycle) = find_cycle(&edges) {
        panic!("module cycle: {}", cycle.join(" → "));
    }
    // The top-level modules (the stages of lib.rs) form no cycle either.
    let top = |m: &str| m.split("::").next().unwrap_or("").to_string();
    let mut stages: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (from, targets) in &edges {
        let entry = stages.entry(top(from)).or_default();
        entry.extend(targets.iter().map(|t| top(t)).filter(|t| *t != top(from)));
    }
    if let Some(cycle) = find_cycle(&stages) {
        panic!("cycle between top-level modules: {}", cycle.join(" → "));
    }
}

#[test]
fn the_cycle_finder_finds_a_planted_cycle() {
    let mut edges = graph();
    edges.entry("sim::maps".into()).or_default().insert("sim::step".into());
    let cycle = find_cycle(&edges).expect("sim::step → sim::maps → sim::step is a cycle");
    assert!(cycle.contains(&"sim::step".to_string()), "{cycle:?}");
}
