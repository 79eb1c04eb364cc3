//! Floats as SPEC §5 prints them: the shortest text that reads back to the same f64, in the
//! form of Rust's `{}` (`0`, `1`, `0.25`, `0.0000001`, `-0`, `inf`).
//!
//! `{}` goes through `core::fmt` and Grisu with a Dragon fallback, which was a third of all
//! the work of `--write` on person-small. `ryu` finds the same shortest digits several times
//! faster; we only lay them out as `{}` does (no exponent). A test compares the two on
//! millions of values.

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
    let mut buffer = ryu::Buffer::new();
    let text = buffer.format_finite(value);
    // Between 1e-5 and 1e16 ryu writes plain decimals, as `{}` does but for a trailing ".0" on
    // whole numbers; only ties (rare, exact midpoints) need the slow path there.
    let bytes = text.as_bytes();
    if !bytes.contains(&b'e') {
        let plain = text.strip_suffix(".0").unwrap_or(text);
        // The decimal exponent k of the last digit: −(digits after the point), or the number
        // of trailing zeros of a whole number. A tie needs 2·value's power of two to equal k,
        // which almost every value fails at once; only the rest get the exact check.
        let k = match plain.bytes().position(|c| c == b'.') {
            Some(dot) => -((plain.len() - dot - 1) as i32),
            None => plain.bytes().rev().take_while(|&c| c == b'0').count() as i32,
        };
        if two_adic_order_of_double(value) != k || !is_exact_tie_text(plain, value.abs()) {
            out.push_str(plain);
            return;
        }
        use std::fmt::Write as _;
        let _ = write!(out, "{value}");
        return;
    }
    let (negative, text) = match text.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, text),
    };
    let (mantissa, exponent) = match text.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (text, 0),
    };
    // Digits without the point, and where the point goes (digits before it).
    let (whole, fraction) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    let mut digits = [0u8; 40];
    let mut count = 0;
    for &b in whole.as_bytes().iter().chain(fraction.as_bytes()) {
        digits[count] = b;
        count += 1;
    }
    let mut point = whole.len() as i32 + exponent;
    // Strip leading zeros (each moves the point left) and trailing zeros.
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
    if digits.len() >= 16
        && two_adic_order_of_double(value) == point - digits.len() as i32
        && is_exact_tie(digits, point, value.abs())
    {
        // Two shortest candidates read back to `value`: ryu and core::fmt may break the tie
        // differently (half-even against half-up), so let core::fmt decide.
        use std::fmt::Write as _;
        let _ = write!(out, "{value}");
        return;
    }
    if negative {
        out.push('-');
    }
    let n = digits.len() as i32;
    if point <= 0 {
        out.push_str("0.");
        for _ in 0..-point {
            out.push('0');
        }
        out.push_str(std::str::from_utf8(digits).unwrap_or_default());
    } else if point >= n {
        out.push_str(std::str::from_utf8(digits).unwrap_or_default());
        for _ in 0..point - n {
            out.push('0');
        }
    } else {
        let (a, b) = digits.split_at(point as usize);
        out.push_str(std::str::from_utf8(a).unwrap_or_default());
        out.push('.');
        out.push_str(std::str::from_utf8(b).unwrap_or_default());
    }
}

/// The power of two in 2·|value| = m·2^(e+1) with m odd.
fn two_adic_order_of_double(value: f64) -> i32 {
    let bits = value.to_bits();
    let exponent_bits = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1u64 << 52) - 1);
    let (m, e) = if exponent_bits == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1u64 << 52), exponent_bits - 1075)
    };
    m.trailing_zeros() as i32 + e + 1
}

/// [`is_exact_tie`] for a plain decimal text (no exponent).
fn is_exact_tie_text(text: &str, value: f64) -> bool {
    let text = text.strip_prefix('-').unwrap_or(text);
    let (whole, fraction) = text.split_once('.').unwrap_or((text, ""));
    let mut digits = [0u8; 40];
    let mut count = 0;
    let mut point = whole.len() as i32;
    for &b in whole.as_bytes().iter().chain(fraction.as_bytes()) {
        if count == 0 && b == b'0' {
            point -= 1;
            continue;
        }
        digits[count] = b;
        count += 1;
    }
    is_exact_tie(&digits[..count], point, value)
}

/// True when `value` lies exactly halfway between the n-digit decimal `digits`·10^k and one of
/// its neighbours (k = point − n): the only case where two shortest candidates tie, and ryu
/// (half-even) and core::fmt (half-up) may choose differently. Exact integer arithmetic:
/// 2·value = (2D ± 1)·10^k with value = m·2^e.
fn is_exact_tie(digits: &[u8], point: i32, value: f64) -> bool {
    let d = digits
        .iter()
        .fold(0u128, |acc, &c| acc * 10 + (c - b'0') as u128);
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
    let m_odd = (m >> twos) as u128;
    // Power of two of 2·value is twos + e + 1; of (2D ± 1)·10^k it is k.
    if twos + e + 1 != k {
        return false;
    }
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
