//! No import cycle between the modules of cli/src: between the top-level modules (args,
//! checkpoint, lab, ...) and between siblings of every folder (cmd/triaxial and cmd/figures,
//! compare/report and compare/twhc, ...). A cycle means two modules that cannot be read, tested
//! or moved apart; the fix is to move the item both need one layer down (issue 27).
//!
//! The graph is read from the source text: every `crate::...` path and, outside a file's
//! `mod tests`, every `super::...` path, resolved to the module file it names. A reference
//! between a module and one of its ancestors (a folder's mod.rs and its files) is not an edge:
//! that nesting is how Rust spells a folder.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A module as its path below the crate root (`["cmd", "triaxial"]`; `[]` is the crate).
type ModPath = Vec<String>;

/// Every module file below `root`: its module path and its text.
fn modules(root: &Path) -> BTreeMap<ModPath, String> {
    fn walk(dir: &Path, prefix: &ModPath, out: &mut BTreeMap<ModPath, String>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                let mut sub = prefix.clone();
                sub.push(name);
                walk(&p, &sub, out);
            } else if let Some(stem) = name.strip_suffix(".rs") {
                let mut m = prefix.clone();
                if !matches!(stem, "mod" | "lib" | "main") {
                    m.push(stem.to_string());
                }
                let text = std::fs::read_to_string(&p).unwrap();
                out.entry(m).or_default().push_str(&text);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(root, &Vec::new(), &mut out);
    out
}

/// The code of `text` without its comments (a line's text from `//` on), as one string so
/// that a `use` group spanning lines reads as one.
fn code(text: &str) -> String {
    text.lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n")
}

/// The paths a `use`-like reference starting at `start` (just after `crate::` or `super::`)
/// names: `a::b::c`, or each member of a group `a::{b, c::d}` (one level of braces).
fn paths_at(s: &str) -> Vec<Vec<String>> {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut head: Vec<String> = Vec::new();
    let mut rest = s;
    loop {
        if let Some(group) = rest.strip_prefix('{') {
            let inner = &group[..group.find('}').unwrap_or(group.len())];
            return inner
                .split(',')
                .map(|m| m.trim())
                .filter(|m| !m.is_empty())
                .map(|m| {
                    let mut p = head.clone();
                    p.extend(m.split("::").map(|x| x.trim().to_string()));
                    p
                })
                .collect();
        }
        let n = rest.find(|c: char| !ident(c)).unwrap_or(rest.len());
        head.push(rest[..n].to_string());
        rest = &rest[n..];
        match rest.strip_prefix("::") {
            Some(r) => rest = r.trim_start(),
            None => return vec![head],
        }
    }
}

/// The longest prefix of `path` that is a module.
fn resolve(path: &[String], mods: &BTreeMap<ModPath, String>) -> ModPath {
    (0..=path.len())
        .rev()
        .map(|n| path[..n].to_vec())
        .find(|p| mods.contains_key(p))
        .unwrap_or_default()
}

/// The edges of the import graph: for each reference from module `a` to module `b`, the
/// children of their deepest common ancestor that hold them (none when one holds the other).
fn edges(mods: &BTreeMap<ModPath, String>) -> BTreeSet<(ModPath, ModPath)> {
    let mut out = BTreeSet::new();
    for (m, text) in mods {
        let c = code(text);
        let tests_at = c.find("mod tests").unwrap_or(c.len());
        let mut refs: Vec<ModPath> = Vec::new();
        for (i, _) in c.match_indices("crate::") {
            if c[..i].ends_with(|ch: char| ch.is_alphanumeric() || ch == '_' || ch == ':') {
                continue; // `$crate::` or a longer path
            }
            for p in paths_at(&c[i + "crate::".len()..]) {
                refs.push(resolve(&p, mods));
            }
        }
        for (i, _) in c.match_indices("super::") {
            if c[..i].ends_with(|ch: char| ch.is_alphanumeric() || ch == '_' || ch == ':') {
                continue;
            }
            // In the file, `super` is the parent module; in its `mod tests`, the file itself.
            let base: ModPath = if i >= tests_at {
                m.clone()
            } else {
                m[..m.len().saturating_sub(1)].to_vec()
            };
            for p in paths_at(&c[i + "super::".len()..]) {
                let mut full = base.clone();
                full.extend(p);
                refs.push(resolve(&full, mods));
            }
        }
        for r in refs {
            let common = m.iter().zip(&r).take_while(|(x, y)| x == y).count();
            if common < m.len() && common < r.len() {
                out.insert((m[..=common].to_vec(), r[..=common].to_vec()));
            }
        }
    }
    out
}

/// A cycle of the graph, as the modules along it (first repeated last), if there is one.
fn cycle(edges: &BTreeSet<(ModPath, ModPath)>) -> Option<Vec<ModPath>> {
    let mut next: BTreeMap<&ModPath, Vec<&ModPath>> = BTreeMap::new();
    for (a, b) in edges {
        next.entry(a).or_default().push(b);
    }
    // Depth-first search; a node met again while on the stack closes a cycle.
    fn visit<'a>(
        n: &'a ModPath,
        next: &BTreeMap<&'a ModPath, Vec<&'a ModPath>>,
        stack: &mut Vec<&'a ModPath>,
        done: &mut BTreeSet<&'a ModPath>,
    ) -> Option<Vec<ModPath>> {
        if let Some(k) = stack.iter().position(|s| *s == n) {
            let mut c: Vec<ModPath> = stack[k..].iter().map(|s| (*s).clone()).collect();
            c.push(n.clone());
            return Some(c);
        }
        if !done.insert(n) {
            return None;
        }
        stack.push(n);
        for m in next.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, next, stack, done) {
                return Some(c);
            }
        }
        stack.pop();
        None
    }
    let mut done = BTreeSet::new();
    for n in next.keys() {
        if let Some(c) = visit(n, &next, &mut Vec::new(), &mut done) {
            return Some(c);
        }
    }
    None
}

fn show(c: &[ModPath]) -> String {
    c.iter()
        .map(|m| m.join("::"))
        .collect::<Vec<_>>()
        .join(" -> ")
}

#[test]
fn no_import_cycle_between_the_modules_of_cli_src() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mods = modules(&root);
    assert!(mods.contains_key(&vec!["cmd".to_string(), "triaxial".to_string()]));
    let e = edges(&mods);
    // The graph is read at all: cmd uses lab, as every command runs a lab test.
    assert!(e.contains(&(vec!["cmd".to_string()], vec!["lab".to_string()])));
    if let Some(c) = cycle(&e) {
        let why: Vec<String> = c
            .windows(2)
            .map(|w| format!("{} uses {}", w[0].join("::"), w[1].join("::")))
            .collect();
        panic!("import cycle {}: {}", show(&c), why.join("; "));
    }
}

/// The reader finds the cycles it is there to refuse: a synthetic crate with one through a
/// `use` group spanning lines, one between siblings through `super::`, and references that are
/// not edges (a test module's `super::`, a folder's mod.rs using its own file, comments).
#[test]
fn the_reader_finds_a_cycle_where_there_is_one() {
    let dir = std::env::temp_dir().join(format!("dem-acyclic-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let write = |rel: &str, text: &str| {
        let p = dir.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    };
    write("lib.rs", "pub mod a;\npub mod b;\npub mod cmd;\n");
    write(
        "a.rs",
        "use crate::b::{\n    X,\n};\n// crate::cmd::one is a comment\n",
    );
    write("b.rs", "pub struct X;\n");
    write("cmd/mod.rs", "pub mod one;\npub mod two;\nuse one::Y;\n");
    write(
        "cmd/one.rs",
        "use super::two::Z;\npub struct Y;\n#[cfg(test)]\nmod tests {\n    use super::*;\n}\n",
    );
    write(
        "cmd/two.rs",
        "pub struct Z;\nfn f() { let _ = crate::a::g; }\n",
    );
    let acyclic = edges(&modules(&dir));
    assert_eq!(cycle(&acyclic), None, "{acyclic:?}");
    // b uses a (multi-line group): a <-> b.
    write("b.rs", "pub struct X;\nuse crate::{\n    a::g,\n};\n");
    let c = cycle(&edges(&modules(&dir))).expect("a <-> b");
    assert_eq!(show(&c), "a -> b -> a");
    write("b.rs", "pub struct X;\n");
    // two uses one through `super::`: cmd::one <-> cmd::two.
    write("cmd/two.rs", "pub struct Z;\nuse super::{one::Y};\n");
    let c = cycle(&edges(&modules(&dir))).expect("one <-> two");
    assert_eq!(show(&c), "cmd::one -> cmd::two -> cmd::one");
    std::fs::remove_dir_all(&dir).unwrap();
}
