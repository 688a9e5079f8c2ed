//! The library's layering, read from its source: the modules follow the pipeline with one-way
//! arrows (`rotor -> bearing -> controller -> closed_loop -> excitation -> analysis / simulation ->
//! correlation -> neural -> residual -> fault -> diagnosis`, `linalg` below them all, records,
//! the rig file and the study on top), no two files of one module use each other, and the
//! library depends on no command-line, plotting or OS-binding crate.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's top-level modules, lowest first. A module may use only those before it.
const ORDER: [&str; 18] = [
    "linalg",
    "rotor",
    "bearing",
    "controller",
    "closed_loop",
    "excitation",
    "rig",
    "analysis",
    "simulation",
    "correlation",
    "neural",
    "residual",
    "fault",
    "diagnosis",
    "record",
    "monitor",
    "config",
    "study",
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(p: &Path, out: &mut Vec<PathBuf>) {
    if p.is_file() {
        out.push(p.to_path_buf());
        return;
    }
    for e in std::fs::read_dir(p).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The source without comments (so that prose naming a module does not count as a use).
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every identifier that follows `prefix` in `text` (`crate::` -> `rotor`, ...).
fn idents_after(text: &str, prefix: &str) -> BTreeSet<String> {
    let mut v = BTreeSet::new();
    let mut rest = text;
    while let Some(i) = rest.find(prefix) {
        let after = &rest[i + prefix.len()..];
        let id: String = after
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if !id.is_empty() {
            v.insert(id);
        }
        rest = after;
    }
    v
}

/// Names used from `use crate::{a, b::c}` groups as well as `crate::a::...` paths.
fn crate_modules(text: &str) -> BTreeSet<String> {
    let mut v = idents_after(text, "crate::");
    let mut rest = text;
    while let Some(i) = rest.find("crate::{") {
        let after = &rest[i + "crate::{".len()..];
        let mut depth = 1;
        let mut end = 0;
        for (k, c) in after.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = k;
                        break;
                    }
                }
                _ => {}
            }
        }
        let group = &after[..end];
        let mut depth = 0;
        let mut piece = String::new();
        let mut pieces = Vec::new();
        for c in group.chars() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => pieces.push(std::mem::take(&mut piece)),
                _ => piece.push(c),
            }
        }
        pieces.push(piece);
        for p in pieces {
            let id: String = p
                .trim()
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if !id.is_empty() {
                v.insert(id);
            }
        }
        rest = after;
    }
    v
}

#[test]
fn every_module_uses_only_the_modules_below_it() {
    let lib = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    let declared: Vec<String> = lib
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';').to_string())
        .collect();
    for m in &declared {
        assert!(
            ORDER.contains(&m.as_str()),
            "module `{m}` of lib.rs has no place in the stated order"
        );
    }
    let mut checked = 0;
    let mut violations = Vec::new();
    for (level, m) in ORDER.iter().enumerate() {
        let dir = src().join(m);
        let path = if dir.is_dir() {
            dir
        } else {
            src().join(format!("{m}.rs"))
        };
        if !path.exists() {
            continue;
        }
        let mut files = Vec::new();
        rust_files(&path, &mut files);
        for f in files {
            checked += 1;
            for used in crate_modules(&code(&f)) {
                let Some(l) = ORDER.iter().position(|o| *o == used) else {
                    continue;
                };
                if l > level {
                    violations.push(format!(
                        "{} (layer {m}) uses crate::{used}, a layer above it",
                        f.strip_prefix(src()).unwrap().display()
                    ));
                }
            }
        }
    }
    assert!(checked > 80, "only {checked} files checked");
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

/// The files of one module (a directory), by file stem, and the sibling files each one uses.
fn sibling_uses(dir: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "rs") {
            files.push(p);
        }
    }
    let stems: BTreeSet<String> = files
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .filter(|s| s != "mod")
        .collect();
    let module = dir.file_name().unwrap().to_string_lossy().into_owned();
    let mut out = BTreeMap::new();
    for f in &files {
        let stem = f.file_stem().unwrap().to_string_lossy().into_owned();
        if stem == "mod" {
            continue;
        }
        let text = code(f);
        let mut used: BTreeSet<String> = idents_after(&text, "super::");
        used.extend(idents_after(&text, &format!("crate::{module}::")));
        let used: BTreeSet<String> = used
            .into_iter()
            .filter(|u| stems.contains(u) && *u != stem)
            .collect();
        out.insert(stem, used);
    }
    out
}

fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = stack.iter().position(|s| s == n) {
            let mut c = stack[i..].to_vec();
            c.push(n.to_string());
            return Some(c);
        }
        if done.contains(n) {
            return None;
        }
        stack.push(n.to_string());
        for m in g.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, g, stack, done) {
                return Some(c);
            }
        }
        stack.pop();
        done.insert(n.to_string());
        None
    }
    let mut done = BTreeSet::new();
    for n in graph.keys() {
        if let Some(c) = visit(n, graph, &mut Vec::new(), &mut done) {
            return Some(c);
        }
    }
    None
}

fn module_dirs(root: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(root).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.push(p.clone());
            module_dirs(&p, out);
        }
    }
}

#[test]
fn no_two_files_of_a_module_use_each_other() {
    let cli = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ambfdi-cli/src");
    let mut dirs = Vec::new();
    module_dirs(&src(), &mut dirs);
    module_dirs(&cli, &mut dirs);
    assert!(dirs.len() > 15);
    let cycles: Vec<String> = dirs
        .iter()
        .filter_map(|d| {
            find_cycle(&sibling_uses(d)).map(|c| format!("{}: {}", d.display(), c.join(" -> ")))
        })
        .collect();
    assert!(cycles.is_empty(), "file cycles:\n{}", cycles.join("\n"));
}

#[test]
fn the_library_depends_on_no_cli_plotting_or_os_crate() {
    let manifest =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml")).unwrap();
    let deps = manifest
        .split("\n[dependencies]")
        .nth(1)
        .expect("a [dependencies] table")
        .split("\n[")
        .next()
        .unwrap();
    let names: Vec<&str> = deps
        .lines()
        .filter_map(|l| l.split(['=', '.']).next())
        .map(str::trim)
        .filter(|n| !n.is_empty() && !n.starts_with('#'))
        .collect();
    assert!(names.contains(&"nalgebra"), "{names:?}");
    for banned in [
        "clap",
        "anyhow",
        "indicatif",
        "plotters",
        "png",
        "libc",
        "pyo3",
    ] {
        assert!(!names.contains(&banned), "the library depends on {banned}");
    }
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    for f in files {
        let text = code(&f);
        for banned in ["anyhow::", "clap::", "indicatif::", "plotters::", "libc::"] {
            assert!(!text.contains(banned), "{} uses {banned}", f.display());
        }
    }
}
