//! Every rig file the README shows builds, and its closed loop is stable: a ```toml block with a
//! `[material]` table is a whole rig file; a block with `[[channel]]` entries is a channel map,
//! which must parse; a block with `[machine.` tables is a fleet file (loaded by ambfdi-fleet's
//! `tests/readme_fleet.rs`); a smaller one (a controller table) is tried as the controller of the
//! last `[[bearing]]` entry of the whole one before it.

#[path = "support/readme_blocks.rs"]
mod readme_blocks;
use readme_blocks::toml_blocks;

/// `fragment` (a controller table) in place of the controller of the last `[[bearing]]` entry of
/// `whole`, right after that entry.
fn with_fragment(whole: &str, fragment: &str) -> String {
    let start = whole.rfind("[[bearing]]").expect("the rig has a bearing");
    let end = whole[start + 1..]
        .find("\n[")
        .map(|i| start + 1 + i + 1)
        .unwrap_or(whole.len());
    let entry: String = whole[start..end]
        .lines()
        .filter(|l| !l.trim_start().starts_with("controller"))
        .map(|l| format!("{l}\n"))
        .collect();
    format!("{}{entry}{fragment}\n{}", &whole[..start], &whole[end..])
}

fn check(text: &str, name: &str) {
    let cfg = ambfdi::config::parse(text, name).unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
    let cl = cfg
        .rig
        .closed_loop()
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let s = cl
        .require_stable()
        .unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
    assert!(s.stable, "{name}");
}

#[test]
fn the_readme_rigs_are_stable() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"))
        .expect("the README");
    let blocks = toml_blocks(&readme);
    assert!(blocks.len() >= 2, "{} toml blocks", blocks.len());
    let mut whole: Option<String> = None;
    for (i, b) in blocks.iter().enumerate() {
        let name = format!("README toml block {}", i + 1);
        if b.contains("[material]") {
            check(b, &name);
            whole = Some(b.clone());
        } else if b.contains("[machine.") {
            // A fleet file: ambfdi-fleet's tests/readme_fleet.rs loads it.
        } else if b.contains("[[channel]]") {
            let map = ambfdi::record::ChannelMap::parse(b, &name)
                .unwrap_or_else(|e| panic!("{name}: {e}\n{b}"));
            assert!(map.channels.len() >= 2, "{name}");
        } else {
            let w = whole
                .as_ref()
                .unwrap_or_else(|| panic!("{name}: a fragment before any whole rig file"));
            check(&with_fragment(w, b), &name);
        }
    }
}
