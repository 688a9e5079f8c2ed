//! Subjects, streams and buckets named from the prefix; machine names checked.

use ambfdi_fleet::names::*;

#[test]
fn names_follow_the_prefix() {
    let n = Names::new("plant.hall-2").unwrap();
    assert_eq!(n.samples("m1"), "plant.hall-2.m1.samples");
    assert_eq!(n.samples_stream(), "PLANT_HALL_2_SAMPLES");
    assert_eq!(n.all("windows"), "plant.hall-2.*.windows");
    assert_eq!(n.machine_of("plant.hall-2.m1.samples"), Some("m1"));
    assert_eq!(n.machine_of("plant.hall-2.m1.windows"), None);
    assert_eq!(n.machine_of("other.m1.samples"), None);
    assert!(Names::new("a..b").is_err());
    assert!(Names::new("a.*").is_err());
    assert!(check_machine("pump 1").is_err());
    assert!(check_machine("a.b").is_err());
    assert!(check_machine("pump-1_B").is_ok());
}
