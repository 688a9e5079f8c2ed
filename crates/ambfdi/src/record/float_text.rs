//! Numbers as CSV text: the shortest decimal that reads back to the same f64 (zmij's
//! Schubfach, serde_json's own printer), about three times faster than `format!("{v:e}")`.

/// Append `v` in the fewest digits that read back to the same f64: `-3.25e-7`, `0.00125`,
/// `12.5` (zmij's form: an exponent outside about 1e-5..1e16); `NaN`, `inf`, `-inf` for the
/// values that are not finite.
pub fn push_shortest(out: &mut Vec<u8>, v: f64, buf: &mut zmij::Buffer) {
    out.extend_from_slice(buf.format(v).as_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn text(v: f64) -> String {
        let mut s = Vec::new();
        push_shortest(&mut s, v, &mut zmij::Buffer::new());
        String::from_utf8(s).unwrap()
    }

    /// Significant digits of a number's text.
    fn digits(s: &str) -> usize {
        let m = s.split(['e', 'E']).next().unwrap_or_default();
        let d: String = m.chars().filter(char::is_ascii_digit).collect();
        d.trim_start_matches('0').trim_end_matches('0').len().max(1)
    }

    /// Against the standard library (an independent shortest-digits printer, Grisu with a
    /// Dragon fallback): every text reads back to the same f64, in as few significant digits
    /// as `format!("{v:e}")` uses, over random bit patterns (every exponent) and sample-like
    /// values; the edge cases read back too.
    #[test]
    fn texts_read_back_exactly_in_the_fewest_digits() {
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(7);
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            5e-324,
            -5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            1e21,
            1e-7,
            2.5e-5,
            100.0,
        ];
        let values = (0..400_000).map(|i| {
            if i % 2 == 0 {
                f64::from_bits(rng.random::<u64>())
            } else {
                (rng.random::<f64>() - 0.5) * 10f64.powi(rng.random_range(-12..7))
            }
        });
        for v in special.into_iter().chain(values).filter(|v| v.is_finite()) {
            let s = text(v);
            let back: f64 = s.parse().unwrap_or_else(|e| panic!("{s}: {e}"));
            assert_eq!(back.to_bits(), v.to_bits(), "{s} reads back as {back:e}");
            assert_eq!(digits(&s), digits(&format!("{v:e}")), "{s} vs {v:e}");
        }
        assert_eq!(text(f64::NAN).parse::<f64>().map(f64::is_nan), Ok(true));
        assert_eq!(text(f64::INFINITY).parse::<f64>(), Ok(f64::INFINITY));
        assert_eq!(
            text(f64::NEG_INFINITY).parse::<f64>(),
            Ok(f64::NEG_INFINITY)
        );
    }
}
