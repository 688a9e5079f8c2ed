//! The sample block's wire format (README "Fleet"): round trip, checksum, every flipped byte and
//! every truncation refused, named header errors.

use ambfdi_fleet::block::*;

fn block(labels: bool) -> SampleBlock {
    SampleBlock {
        first_sample: 123_456,
        rate_hz: 1e4,
        t0: -0.5,
        labels: labels.then(|| vec!["z1".into(), "i_z1".into(), "sensor:z4".into()]),
        columns: 3,
        values: (0..30).map(|i| (i as f64 * 0.37).sin() * 1e-5).collect(),
    }
}

#[test]
fn crc_is_zlib_crc32() {
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    assert_eq!(crc32(b""), 0);
}

#[test]
fn blocks_round_trip_with_and_without_labels() {
    for labels in [true, false] {
        let b = block(labels);
        let bytes = b.encode().unwrap();
        let back = SampleBlock::decode(&bytes).unwrap();
        assert_eq!(back, b);
        assert_eq!(back.rows(), 10);
        assert_eq!(back.end_sample(), 123_466);
        // Values bit for bit.
        for (x, y) in back.values.iter().zip(&b.values) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
    }
    let bytes = block(true).encode().unwrap();
    assert_eq!(
        bytes.len(),
        HEADER_BYTES + (2 + 2) + (2 + 4) + (2 + 9) + 8 * 30 + 4
    );
    assert_eq!(&bytes[..4], b"AMBS");
}

#[test]
fn every_flipped_byte_and_every_truncation_is_an_error() {
    let bytes = block(true).encode().unwrap();
    for i in 0..bytes.len() {
        let mut b = bytes.clone();
        b[i] ^= 0x10;
        assert!(SampleBlock::decode(&b).is_err(), "byte {i} flipped");
    }
    for n in 0..bytes.len() {
        let e = SampleBlock::decode(&bytes[..n]).unwrap_err();
        assert!(
            matches!(
                e,
                BlockError::Truncated { .. } | BlockError::Checksum { .. }
            ),
            "{n}: {e}"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert_eq!(SampleBlock::decode(&longer), Err(BlockError::Trailing(1)));
}

#[test]
fn header_errors_are_named() {
    let bytes = block(false).encode().unwrap();
    let mut b = bytes.clone();
    b[0] = b'X';
    assert!(matches!(
        SampleBlock::decode(&b),
        Err(BlockError::Magic { .. })
    ));
    let mut b = bytes.clone();
    b[4] = 9;
    assert_eq!(SampleBlock::decode(&b), Err(BlockError::Version(9)));
    let mut b = bytes.clone();
    b[6] = 4;
    assert_eq!(SampleBlock::decode(&b), Err(BlockError::Flags(4)));
    let e = SampleBlock::decode(&bytes[..10]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "sample block truncated: 44 bytes needed, 10 present"
    );
}

#[test]
fn bad_blocks_are_not_encoded() {
    let mut b = block(true);
    b.values[7] = f64::NAN;
    let e = b.encode().unwrap_err();
    assert!(
        matches!(
            e,
            BlockError::NonFinite {
                row: 2,
                sample: 123_458,
                column: 1,
                ..
            }
        ),
        "{e}"
    );
    let mut b = block(true);
    b.labels = Some(vec!["a".into()]);
    assert!(
        b.encode()
            .unwrap_err()
            .to_string()
            .contains("1 labels for 3 columns")
    );
    let mut b = block(false);
    b.rate_hz = 0.0;
    assert!(b.encode().is_err());
    let mut b = block(false);
    b.columns = 1;
    b.values = vec![0.0; MAX_BLOCK_BYTES / 8];
    assert!(b.encode().unwrap_err().to_string().contains("fewer rows"));
}
