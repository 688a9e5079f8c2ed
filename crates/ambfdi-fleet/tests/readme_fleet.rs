//! The fleet file the README shows loads: written beside two detectors and the README's own
//! channel map, under the names it gives, it reads as a default detector, a machine with its
//! own detector and map, and its false-alarm target.

use std::path::Path;

use ambfdi::diagnosis::train_detector;
use ambfdi_fleet::config::FleetConfig;

#[path = "../../ambfdi/tests/support/readme_blocks.rs"]
mod readme_blocks;

/// The ```toml blocks of the README that contain `needle`.
fn blocks(needle: &str) -> Vec<String> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"))
        .expect("the README");
    readme_blocks::toml_blocks(&readme)
        .into_iter()
        .filter(|b| b.contains(needle))
        .collect()
}

#[test]
fn the_readme_fleet_file_loads() {
    let fleet = blocks("[machine.");
    assert_eq!(fleet.len(), 1, "one fleet file in the README");
    let map = blocks("[[channel]]");
    assert!(!map.is_empty(), "a channel map in the README");
    let dir = std::env::temp_dir().join(format!("ambfdi-readme-fleet-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = ambfdi::config::load(None).unwrap();
    let mut settings = ambfdi::config::detector_settings(&cfg).unwrap();
    settings.training.samples = 40;
    settings.training.candidates = 1;
    let detector = train_detector(&cfg.rig, &settings, &|_| {}).unwrap();
    let write = |name: &str, text: &str| std::fs::write(Path::new(&dir).join(name), text).unwrap();
    write("d.json", &detector.to_json());
    write("pump.json", &detector.to_json());
    write("pump-1.map.toml", &map[0]);
    write("fleet.toml", &fleet[0]);
    let f = FleetConfig::load(&dir.join("fleet.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert!(f.default.is_some());
    let pump = &f.machines["pump-1"];
    assert!(pump.detector_path.ends_with("pump.json"));
    assert!(pump.map.is_some());
    assert_eq!(f.false_alarm_hours, 1000.0);
    let _ = std::fs::remove_dir_all(&dir);
}
