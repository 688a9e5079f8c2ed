//! The shape the code is kept to: no source file of the workspace over 800 lines, no function
//! over 150 lines (a function ends at the first line indented as its `fn` that closes a brace).

use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 800;
const MAX_FN_LINES: usize = 150;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n == "target") {
                continue;
            }
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// `(name, first line, length)` of every function in `text`.
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut found = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let l = lines[i];
        let t = l.trim_start();
        let indent = l.len() - t.len();
        let t = t
            .strip_prefix("pub(crate) ")
            .or_else(|| t.strip_prefix("pub(super) "))
            .or_else(|| t.strip_prefix("pub "))
            .unwrap_or(t);
        let t = t.strip_prefix("async ").unwrap_or(t);
        let t = t.strip_prefix("unsafe ").unwrap_or(t);
        if let Some(rest) = t.strip_prefix("fn ") {
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            // A declaration without a body (a trait's) ends with `;`.
            let mut j = i;
            while j < lines.len() && !lines[j].contains('{') && !lines[j].trim_end().ends_with(';')
            {
                j += 1;
            }
            if j < lines.len() && lines[j].trim_end().ends_with(';') {
                i = j + 1;
                continue;
            }
            // A body on one line.
            if lines[j].trim_end().ends_with('}') && j == i {
                i += 1;
                continue;
            }
            let mut k = j + 1;
            while k < lines.len() {
                let lk = lines[k];
                let ind = lk.len() - lk.trim_start().len();
                if ind == indent && lk.trim_start().starts_with('}') {
                    break;
                }
                k += 1;
            }
            found.push((name, i + 1, k - i + 1));
            i = k + 1;
            continue;
        }
        i += 1;
    }
    found
}

#[test]
fn the_function_finder_measures_what_it_should() {
    let text = "fn a() {\n    x;\n}\n\npub fn b(\n    y: u8,\n) -> u8 {\n    if y > 0 {\n        1\n    } else {\n        2\n    }\n}\ntrait T {\n    fn c(&self);\n}\nfn d() {}\n";
    let f = functions(text);
    assert_eq!(
        f,
        vec![("a".to_string(), 1, 3), ("b".to_string(), 5, 9)],
        "{f:?}"
    );
}

#[test]
fn files_and_functions_are_small() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files = Vec::new();
    rust_files(&root.join("crates"), &mut files);
    assert!(files.len() > 50, "{} files", files.len());
    let mut problems = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let n = text.lines().count();
        let name = f.strip_prefix(&root).unwrap_or(f).display().to_string();
        if n > MAX_FILE_LINES {
            problems.push(format!("{name}: {n} lines (at most {MAX_FILE_LINES})"));
        }
        for (func, line, len) in functions(&text) {
            if len > MAX_FN_LINES {
                problems.push(format!(
                    "{name}:{line}: fn {func} is {len} lines (at most {MAX_FN_LINES})"
                ));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
