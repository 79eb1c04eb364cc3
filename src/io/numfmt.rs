//! Floats as SPEC §5 prints them: the shortest text that reads back to the same f64, in the
//! form of Rust's `{}` (`0`, `1`, `0.25`, `0.0000001`, `-0`, `inf`).
//!
//! `{}` goes through `core::fmt` and Grisu with a Dragon fallback, which was a third of all
//! the work of `--write` on person-small. `zmij` (Schubfach with xjb's refinements, by
//! ryu's author) finds the same shortest digits several times faster, and faster than ryu;
//! we only lay them out as `{}` does (no exponent). A test compares the two on millions of
//! values.

/// The short line texts are laid out in (sign, `0.`, zeros and digits): nearly all of them.
const LINE: usize = 64;

/// The longest text `{}` prints: `-0.`, the 323 zeros after the point of −5e-324's digits,
/// and at most 17 digits.
const LONGEST: usize = 3 + 323 + 17;

/// Appends `value` to `out` exactly as `format!("{value}")` would.
pub fn push_f64(out: &mut String, value: f64) {
    if !value.is_finite() {
        out.push_str(if value.is_nan() {
            "NaN"
        } else if value > 0.0 {
            "inf"
        } else {
            "-inf"
        });
        return;
    }
    if value == 0.0 {
        out.push_str(if value.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    let mut buffer = zmij::Buffer::new();
    let text = buffer.format_finite(value).as_bytes();
    // zmij writes `[-]d[.ddd]e(+|-)x[x[x]]` (`1e-7`, `5.2592017182379746e-24`) or, for
    // decimal exponents −5 to 15, `[-]ddd.ddd` (`12.34`, `0.001234`, `12340000000.0`). All
    // `{}` needs is the significant digits and the decimal point's place (digits before it):
    // it never uses an exponent. The pieces are found by position and copied whole (a pass
    // over every byte was most of this function's work).
    let body = &text[usize::from(text[0] == b'-')..];
    let mut digits = [0u8; 40];
    let mut count;
    let mut point;
    let exponent_at = (body.len().saturating_sub(5)..body.len().saturating_sub(2))
        .rev()
        .find(|&k| body[k] == b'e');
    if let Some(e) = exponent_at {
        // The exponent: `e`, a sign and one to three digits.
        let exponent = body[e + 2..]
            .iter()
            .fold(0i32, |acc, &c| acc * 10 + (c - b'0') as i32);
        let exponent = if body[e + 1] == b'-' {
            -exponent
        } else {
            exponent
        };
        // `d` or `d.ddd`: one digit before the point.
        digits[0] = body[0];
        count = 1;
        if e > 1 {
            let fraction = &body[2..e];
            digits[1..1 + fraction.len()].copy_from_slice(fraction);
            count += fraction.len();
        }
        point = 1 + exponent;
    } else {
        let dot = body.iter().position(|&c| c == b'.').unwrap_or(body.len());
        let (whole, fraction) = (&body[..dot], &body[(dot + 1).min(body.len())..]);
        digits[..whole.len()].copy_from_slice(whole);
        digits[whole.len()..whole.len() + fraction.len()].copy_from_slice(fraction);
        count = whole.len() + fraction.len();
        point = whole.len() as i32;
    }
    // Leading zeros (`0.000123`) each move the point left; trailing ones (`100.0`) go.
    let mut start = 0;
    while start < count && digits[start] == b'0' {
        start += 1;
        point -= 1;
    }
    let mut end = count;
    while end > start && digits[end - 1] == b'0' {
        end -= 1;
    }
    let digits = &digits[start..end];
    // At an exact tie two shortest candidates read back to `value`, and zmij and
    // core::fmt (half-up) may choose differently: core::fmt decides.
    if is_exact_tie(digits, point, value.abs()) {
        use std::fmt::Write as _;
        let _ = write!(out, "{value}");
        return;
    }
    let n = digits.len() as i32;
    let negative = usize::from(value < 0.0);
    // The text's length: `0.` and −point zeros before the digits, or the digits and
    // point − n zeros, or the digits with a point inside them.
    let length = negative
        + if point <= 0 {
            2 + (-point) as usize + digits.len()
        } else if point >= n {
            point as usize
        } else {
            digits.len() + 1
        };
    // Laid out in a line of zeros and appended at once: one copy into `out` instead of four or
    // five small ones (this was a third of the time of W.out). Nearly every text fits the short
    // line; only |value| below about 1e-40 or above 1e60 needs the long one.
    if length <= LINE {
        push_laid_out::<LINE>(out, digits, point, negative, length);
    } else {
        push_laid_out::<LONGEST>(out, digits, point, negative, length);
    }
}

/// Appends the `length`-byte text of `digits` with the decimal point `point` digits in
/// (before them when ≤ 0, zeros after them when past their end), `-` first if `negative`,
/// laid out in a line of N zeros (N ≥ `length`).
fn push_laid_out<const N: usize>(
    out: &mut String,
    digits: &[u8],
    point: i32,
    negative: usize,
    length: usize,
) {
    let n = digits.len() as i32;
    let mut line = [b'0'; N];
    if negative == 1 {
        line[0] = b'-';
    }
    let text = &mut line[negative..length];
    if point <= 0 {
        text[1] = b'.';
        let first = text.len() - digits.len();
        text[first..].copy_from_slice(digits);
    } else if point >= n {
        text[..digits.len()].copy_from_slice(digits);
    } else {
        let point = point as usize;
        text[..point].copy_from_slice(&digits[..point]);
        text[point] = b'.';
        text[point + 1..].copy_from_slice(&digits[point..]);
    }
    // SAFETY: `line` holds only ASCII (`-`, `.` and digits), so it is valid UTF-8.
    out.push_str(unsafe { std::str::from_utf8_unchecked(&line[..length]) });
}

/// True when `value` lies exactly halfway between the n-digit decimal `digits`·10^k and one of
/// its neighbours (k = point − n): the only case where two shortest candidates tie, and zmij
/// (half-even) and core::fmt (half-up) may choose differently. Exact integer arithmetic:
/// 2·value = (2D ± 1)·10^k with value = m·2^e.
fn is_exact_tie(digits: &[u8], point: i32, value: f64) -> bool {
    let k = point - digits.len() as i32;
    let bits = value.to_bits();
    let exponent_bits = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1u64 << 52) - 1);
    let (m, e) = if exponent_bits == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1u64 << 52), exponent_bits - 1075)
    };
    let twos = m.trailing_zeros() as i32;
    // Power of two of 2·value is twos + e + 1; of (2D ± 1)·10^k it is k. Almost every value
    // fails here, before any wide arithmetic.
    if twos + e + 1 != k {
        return false;
    }
    let m_odd = (m >> twos) as u128;
    let d = digits
        .iter()
        .fold(0u128, |acc, &c| acc * 10 + (c - b'0') as u128);
    for t in [2 * d + 1, 2 * d - 1] {
        // Odd parts: m_odd·5^(−k) = t when k < 0, m_odd = t·5^k when k ≥ 0.
        let matches = if k >= 0 {
            5u128
                .checked_pow(k as u32)
                .and_then(|p| p.checked_mul(t))
                .is_some_and(|rhs| rhs == m_odd)
        } else {
            5u128
                .checked_pow((-k) as u32)
                .and_then(|p| p.checked_mul(m_odd))
                .is_some_and(|lhs| lhs == t)
        };
        if matches {
            return true;
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::push_f64;

    fn same_as_display(value: f64) {
        let mut ours = String::new();
        push_f64(&mut ours, value);
        assert_eq!(ours, format!("{value}"), "bits {:#x}", value.to_bits());
    }

    #[test]
    fn special_and_edge_values_print_as_rust_does() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.25,
            5.841255391913258,
            0.0083333,
            1e-7,
            1.5e-7,
            1e-5,
            9.999e-6,
            1e15,
            1e16,
            1e21,
            1.7976931348623157e308,
            5e-324,
            2.2250738585072014e-308,
            123456789012345680.0,
            0.1 + 0.2,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            // An exact tie: …562.25 lies halfway between …562.2 and …562.3.
            f64::from_bits(0x4317_9085_685d_83c9),
        ] {
            same_as_display(v);
        }
    }

    #[test]
    fn texts_around_the_one_piece_length_print_as_rust_does() {
        // Lengths from a few characters to past the 64 laid out in one piece, both signs,
        // small and large magnitudes, short and 17-digit significands.
        for k in 0..90 {
            for significand in [1.0, 1.5, 1.2345678901234567, 9.999999999999998] {
                for sign in [1.0, -1.0] {
                    same_as_display(sign * significand * 10f64.powi(-k));
                    same_as_display(sign * significand * 10f64.powi(k));
                }
            }
        }
    }

    #[test]
    fn random_bit_patterns_print_as_rust_does() {
        // A fixed xorshift sequence: every exponent range, subnormals included.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..1_000_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            same_as_display(f64::from_bits(state));
        }
    }

    #[test]
    fn typical_data_values_print_as_rust_does() {
        // Six-decimal course data, weights near 0 and 1, and integers.
        let mut state = 12345u64;
        for k in 0..300_000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
            same_as_display(unit);
            same_as_display((unit * 2e7).round() / 1e6 - 10.0);
            same_as_display(1.0 - unit * 1e-9);
            same_as_display(k as f64);
        }
    }
}
