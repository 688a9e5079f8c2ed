//! The README's fenced code blocks, for the tests that load what the README shows (`readme_rigs`
//! here, `readme_fleet` in ambfdi-fleet, which includes this file by path).

/// The bodies of the ```toml blocks of `text`, in order.
pub fn toml_blocks(text: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        match current.as_mut() {
            None if line.trim_start().starts_with("```toml") => current = Some(String::new()),
            None => {}
            Some(b) if line.trim_start().starts_with("```") => {
                blocks.push(std::mem::take(b));
                current = None;
            }
            Some(b) => {
                b.push_str(line);
                b.push('\n');
            }
        }
    }
    blocks
}
