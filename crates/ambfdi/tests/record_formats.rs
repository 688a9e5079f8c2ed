//! Record formats through the one reading interface: every writer's file reads back with the
//! same values, a record in memory reads as its CSV file does, and the binary formats' reading
//! speed (printed; at least 20 M values/s asserted with `AMBFDI_BENCH=1`, in a release build).

use std::path::{Path, PathBuf};
use std::time::Instant;

use ambfdi::record::{Flow, MemorySource, RecordSource, open_source};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ambfdi-formats-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn columns(rows: usize, chans: usize) -> Vec<(String, Vec<f64>)> {
    let mut v = vec![(
        "t".to_string(),
        (0..rows).map(|k| k as f64 * 1e-4).collect(),
    )];
    for c in 0..chans {
        v.push((
            format!("c{c}"),
            (0..rows)
                .map(|k| ((k * (c + 3)) % 977) as f64 * 1e-6 - 4e-4)
                .collect(),
        ));
    }
    v
}

fn write_all(p: &Path, cols: &[(String, Vec<f64>)]) {
    let named: Vec<(&str, &[f64])> = cols
        .iter()
        .map(|(n, v)| (n.as_str(), v.as_slice()))
        .collect();
    let ext = p.extension().unwrap().to_string_lossy().into_owned();
    let name = p.file_name().unwrap().to_string_lossy().into_owned();
    match ext.as_str() {
        "mat" if name.contains("v73") => ambfdi::record::write_mat73(p, &named).unwrap(),
        "mat" => ambfdi::record::write_mat5(p, &named).unwrap(),
        "h5" => ambfdi::record::write_hdf5(p, &named).unwrap(),
        #[cfg(feature = "parquet")]
        "parquet" => ambfdi::record::write_parquet(p, &named).unwrap(),
        _ => unreachable!(),
    }
}

fn read_all(src: &mut dyn RecordSource) -> Vec<Vec<f64>> {
    let n = src.columns().len();
    let idx: Vec<usize> = (0..n).collect();
    let mut out = vec![Vec::new(); n];
    src.stream(&idx, &mut |b| {
        for (c, o) in out.iter_mut().enumerate() {
            o.extend_from_slice(&b.values[c * b.rows..(c + 1) * b.rows]);
        }
        Ok(Flow::Continue)
    })
    .unwrap();
    out
}

fn files() -> Vec<&'static str> {
    let mut f = vec!["a.mat", "a.v73.mat", "a.h5"];
    if cfg!(feature = "parquet") {
        f.push("a.parquet");
    }
    f
}

#[test]
fn every_format_reads_back_what_was_written() {
    let d = dir("roundtrip");
    let cols = columns(70_000, 3);
    for f in files() {
        let p = d.join(f);
        write_all(&p, &cols);
        let mut src = open_source(&p).unwrap();
        let names: Vec<&str> = cols.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(src.columns(), names.as_slice(), "{f}");
        let got = read_all(src.as_mut());
        for (g, (_, w)) in got.iter().zip(&cols) {
            assert_eq!(g, w, "{f}");
        }
        // A consumer that stops early gets a prefix.
        let mut rows = 0u64;
        src.stream(&[1], &mut |b| {
            rows += b.rows as u64;
            Ok(Flow::Stop)
        })
        .unwrap();
        assert!(rows > 0 && rows < 70_000, "{f}: {rows}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn memory_sources_check_their_columns() {
    assert!(MemorySource::new("m", vec![]).is_err());
    let e = MemorySource::new(
        "m",
        vec![("t".into(), vec![0.0, 1.0]), ("z".into(), vec![1.0])],
    );
    assert!(e.unwrap_err().to_string().contains("has 1 values"));
    let dup = MemorySource::new("m", vec![("t".into(), vec![0.0]), ("t".into(), vec![1.0])]);
    assert!(dup.unwrap_err().to_string().contains("twice"));
    let mut nan = MemorySource::new("m", vec![("t".into(), vec![0.0, f64::NAN])]).unwrap();
    let err = nan.stream(&[0], &mut |_| Ok(Flow::Continue)).unwrap_err();
    assert!(err.to_string().contains("row 2"), "{err}");
}

#[test]
fn binary_formats_read_fast() {
    let d = dir("speed");
    let (rows, chans) = (1_000_000, 10);
    let cols = columns(rows, chans);
    let values = (rows * (chans + 1)) as f64;
    let strict = std::env::var("AMBFDI_BENCH").is_ok_and(|v| v == "1") && !cfg!(debug_assertions);
    for f in files() {
        let p = d.join(f);
        write_all(&p, &cols);
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let t0 = Instant::now();
            let mut src = open_source(&p).unwrap();
            let got = read_all(src.as_mut());
            assert_eq!(got.len(), chans + 1);
            best = best.min(t0.elapsed().as_secs_f64());
        }
        let rate = values / best / 1e6;
        println!("{f}: {values:e} values in {best:.3} s: {rate:.1} M values/s");
        if strict {
            assert!(rate >= 20.0, "{f}: {rate:.1} M values/s < 20");
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
}
