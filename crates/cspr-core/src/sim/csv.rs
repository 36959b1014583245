//! The CSV text of a log: one line per row, the numbers written as the
//! shortest decimal that reads back to the same `f64`, in the notation of
//! Python's `repr(float)` (`0.001`, `1e-05`, `1.5e+16`, `2.0`, `-0.0`,
//! `inf`, `nan`). The Python package writes its `log.csv` with it, so a file
//! is the same whether its rows were formatted here or by Python.
//!
//! ```
//! use cspr_core::sim::csv::csv_rows;
//! let text = csv_rows(&[0.5, 1e-5, 2.0, f64::NEG_INFINITY], 2);
//! assert_eq!(text, "0.5,1e-05\n2.0,-inf\n");
//! ```

use std::fmt::Write;

/// Exponents from which Python's `repr` leaves fixed notation: a number
/// `d.ddd × 10^e` is written in fixed notation for `-4 <= e < 16`.
const FIXED_EXPONENTS: std::ops::Range<i32> = -4..16;

/// Appends `x` to `out` as Python's `repr(x)` writes it.
pub fn push_repr(out: &mut String, x: f64) {
    push_repr_in(out, &mut String::with_capacity(32), x);
}

/// [`push_repr`] with `scratch` for Rust's own text of `x` (reused by
/// [`csv_rows`], so that a number costs no allocation).
fn push_repr_in(out: &mut String, scratch: &mut String, x: f64) {
    if x.is_nan() {
        out.push_str("nan");
        return;
    }
    if x.is_infinite() {
        out.push_str(if x > 0.0 { "inf" } else { "-inf" });
        return;
    }
    // Rust's `{:e}` gives the shortest round-trip digits, like Python's
    // `repr`: `-1.25e-7`, `3e0`.
    scratch.clear();
    // Writing into a String cannot fail.
    let _ = write!(scratch, "{x:e}");
    let text = scratch.as_bytes();
    let negative = text.first() == Some(&b'-');
    // The digits without the point (at most 17 for an f64), then the
    // decimal exponent of the first one.
    let mut digits = [b'0'; 24];
    let mut n = 0;
    let mut i = usize::from(negative);
    while i < text.len() && text[i] != b'e' {
        if text[i] != b'.' && n < digits.len() {
            digits[n] = text[i];
            n += 1;
        }
        i += 1;
    }
    let exponent: i32 = scratch
        .get(i + 1..)
        .and_then(|e| e.parse().ok())
        .unwrap_or(0);
    let digits = std::str::from_utf8(&digits[..n.max(1)]).unwrap_or("0");
    if negative {
        out.push('-');
    }
    if FIXED_EXPONENTS.contains(&exponent) {
        if exponent < 0 {
            out.push_str("0.");
            for _ in 0..(-exponent - 1) {
                out.push('0');
            }
            out.push_str(digits);
        } else {
            let whole = exponent as usize + 1;
            if digits.len() <= whole {
                out.push_str(digits);
                for _ in digits.len()..whole {
                    out.push('0');
                }
                out.push_str(".0");
            } else {
                out.push_str(&digits[..whole]);
                out.push('.');
                out.push_str(&digits[whole..]);
            }
        }
    } else {
        out.push_str(&digits[..1]);
        if digits.len() > 1 {
            out.push('.');
            out.push_str(&digits[1..]);
        }
        let _ = write!(
            out,
            "e{}{:02}",
            if exponent < 0 { '-' } else { '+' },
            exponent.abs()
        );
    }
}

/// The lines of a row-major matrix of `cols` columns (`data.len()` a
/// multiple of `cols`; a trailing partial row is written as it is), each
/// number as [`push_repr`] writes it, comma-separated, each line ending in
/// `\n`.
pub fn csv_rows(data: &[f64], cols: usize) -> String {
    let mut out = String::with_capacity(data.len() * 20);
    let mut scratch = String::with_capacity(32);
    for row in data.chunks(cols.max(1)) {
        for (k, &x) in row.iter().enumerate() {
            if k > 0 {
                out.push(',');
            }
            push_repr_in(&mut out, &mut scratch, x);
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn repr(x: f64) -> String {
        let mut s = String::new();
        push_repr(&mut s, x);
        s
    }

    #[test]
    fn the_notation_of_python_repr() {
        // Each pair as CPython 3 prints repr(float).
        let cases = [
            (0.0, "0.0"),
            (-0.0, "-0.0"),
            (1.0, "1.0"),
            (0.1, "0.1"),
            (0.0001, "0.0001"),
            (0.00001, "1e-05"),
            (1.25e-7, "1.25e-07"),
            (123.456, "123.456"),
            (1e15, "1000000000000000.0"),
            (1e16, "1e+16"),
            (1.5e16, "1.5e+16"),
            (1e100, "1e+100"),
            (-2.5e-300, "-2.5e-300"),
            (5e-324, "5e-324"),
            (f64::MAX, "1.7976931348623157e+308"),
            (0.1 + 0.2, "0.30000000000000004"),
            (9.81, "9.81"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
            (f64::NAN, "nan"),
        ];
        for (x, want) in cases {
            assert_eq!(repr(x), want, "{x:e}");
        }
    }

    #[test]
    fn every_number_reads_back_to_the_same_bits() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        for _ in 0..20_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = f64::from_bits(state);
            if x.is_finite() {
                let back: f64 = repr(x).parse().unwrap();
                assert_eq!(back.to_bits(), x.to_bits(), "{x:e} -> {}", repr(x));
            }
        }
    }

    #[test]
    fn rows_and_columns() {
        assert_eq!(csv_rows(&[], 3), "");
        assert_eq!(csv_rows(&[1.0, 2.0, 3.0], 3), "1.0,2.0,3.0\n");
        assert_eq!(csv_rows(&[1.0, 2.0, 3.0], 1), "1.0\n2.0\n3.0\n");
    }
}
