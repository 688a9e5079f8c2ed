//! The published values of Silva & Pederiva, Tables 3-5 (MSD %, networks A1, A4, A1c, A4c).

/// The paper's networks, in its column order.
pub const NETWORKS: [&str; 4] = ["A1", "A4", "A1c", "A4c"];

/// Table 3: healthy, white noise 10/20/30 %.
pub const TABLE3: [(f64, [f64; 4]); 3] = [
    (10.0, [0.222, 0.002, 0.690, 0.759]),
    (20.0, [0.282, 0.021, 0.930, 0.821]),
    (30.0, [0.213, 0.051, 0.576, 0.658]),
];

/// Table 4: sensor gain faults (case in the fault grammar), 3000 rpm, 30 % noise.
pub const TABLE4: [(&str, [f64; 4]); 6] = [
    ("sensor-gain:z1=16000", [2.51, 1.34, 45.9, 4.06]),
    ("sensor-gain:z4=16000", [1.29, 3.10, 7.08, 47.88]),
    ("sensor-gain:z1=16000,z4=16000", [2.41, 1.95, 40.53, 45.72]),
    ("sensor-gain:z1=13000", [2.45, 0.68, 62.34, 3.09]),
    ("sensor-gain:z4=13000", [0.67, 3.21, 6.75, 59.13]),
    ("sensor-gain:z1=13000,z4=13000", [3.29, 2.98, 60.78, 55.92]),
];

/// Table 5: bias current faults (the table's "350 mA" labels are a typo for 250 mA; the text says
/// 0.307 -> 0.250 A and 0.307 -> 0.204 A).
pub const TABLE5: [(&str, [f64; 4]); 6] = [
    ("bias-current:z1=0.25", [24.98, 4.25, 36.01, 3.12]),
    ("bias-current:z4=0.25", [2.54, 20.41, 2.61, 37.76]),
    ("bias-current:z1=0.25,z4=0.25", [26.87, 18.33, 35.13, 37.76]),
    ("bias-current:z1=0.204", [31.82, 3.91, 45.07, 5.06]),
    ("bias-current:z4=0.204", [3.98, 28.79, 4.07, 48.96]),
    (
        "bias-current:z1=0.204,z4=0.204",
        [27.41, 25.16, 46.84, 42.95],
    ),
];

/// The networks the paper calls significant in a row (MSD above 10 %).
pub fn significant(values: &[f64; 4]) -> Vec<&'static str> {
    NETWORKS
        .iter()
        .zip(values.iter())
        .filter(|(_, v)| **v > 10.0)
        .map(|(n, _)| *n)
        .collect()
}
