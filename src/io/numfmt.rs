//! Floats as spec §5 prints them: the shortest text that reads back to the same f64, plain
//! decimals (Rust's `{}`: `0`, `1`, `0.25`, `-0`) for 0 and for 1e-4 ≤ |x| < 1e16, Rust's
//! exponent form (`{:e}`: `7.394515218603181e-44`, `1e-5`, `-2.5e20`) otherwise, and `inf`
//! for infinity. Plain decimals alone spelled out hundreds of zeros for the tiny
//! heat-diffusion weights of W.out (docs/numbers.md).
//!
//! `{}` and `{:e}` go through `core::fmt` and Grisu with a Dragon fallback, which was a third
//! of all the work of `--write` on person-small. `zmij` (Schubfach with xjb's refinements, by
//! ryu's author) finds the same shortest digits several times faster, and faster than ryu;
//! we only lay them out as `{}` or `{:e}` does. Tests compare the two on millions of values.

/// The line every text is laid out in: the longest is an exponent form, `-` and 17 digits
/// with their point, then `e-324`, 24 bytes; plain texts (|x| in [1e-4, 1e16)) are at most
/// `-0.0001` and 17 digits, 23 bytes.
pub const LINE: usize = 32;

/// True when §5 writes `value` (finite, nonzero) in exponent form: |value| < 1e-4 or
/// ≥ 1e16. (The f64 nearest 1e-4 lies above 10^-4 and the one below it under, so the
/// comparison with the f64 is the comparison with 10^-4; 1e16 is exact.)
#[inline]
fn exponent_form(value: f64) -> bool {
    !(1e-4..1e16).contains(&value.abs())
}

/// Appends `value` to `out` as §5 writes it: exactly `format!("{value}")` for 0, ±inf, NaN
/// and 1e-4 ≤ |value| < 1e16, and exactly `format!("{value:e}")` for every other value.
pub fn push_f64(out: &mut String, value: f64) {
    let mut line = [0u8; LINE];
    let length = format_f64(value, &mut line);
    // SAFETY: `format_f64` writes only ASCII.
    out.push_str(unsafe { std::str::from_utf8_unchecked(&line[..length]) });
}

/// Appends ` x` — a space, then x as [`push_f64`] writes it — for every x of `values`, with one
/// reservation for all of them and each text stored as one fixed-size copy (a W.out row is
/// B of these: per-value `push_str`s, each a reservation check and a call to `memcpy`, cost
/// as much as finding the digits).
pub fn push_spaced_f64s(out: &mut String, values: impl ExactSizeIterator<Item = f64>) {
    // SAFETY: only ASCII is written (a space and `format_f64`'s texts), so the String stays
    // UTF-8; every write lies within the capacity reserved here (each value writes at most
    // 1 + LINE bytes from the current length, the whole line copied, of which its length is
    // kept), and the length is set to what was written.
    unsafe {
        let bytes = out.as_mut_vec();
        bytes.reserve(values.len() * (1 + LINE));
        let mut length = bytes.len();
        let base = bytes.as_mut_ptr();
        for value in values {
            *base.add(length) = b' ';
            let mut line = [0u8; LINE];
            let n = format_f64(value, &mut line);
            std::ptr::copy_nonoverlapping(line.as_ptr(), base.add(length + 1), LINE);
            length += 1 + n;
        }
        bytes.set_len(length);
    }
}

/// Copies `text` (at most [`LINE`] bytes) to the start of `line` with fixed-size moves: two
/// that overlap for texts of 16 bytes or more, and so on down (a `copy_from_slice` of a
/// variable length is a call to `memcpy`).
#[inline(always)]
fn copy_short(text: &[u8], line: &mut [u8; LINE]) {
    let n = text.len();
    debug_assert!(n <= LINE);
    if n >= 16 {
        line[..16].copy_from_slice(&text[..16]);
        line[n - 16..n].copy_from_slice(&text[n - 16..]);
    } else if n >= 8 {
        line[..8].copy_from_slice(&text[..8]);
        line[n - 8..n].copy_from_slice(&text[n - 8..]);
    } else if n >= 4 {
        line[..4].copy_from_slice(&text[..4]);
        line[n - 4..n].copy_from_slice(&text[n - 4..]);
    } else if n > 0 {
        // 1 to 3 bytes: the first, the middle and the last cover them all.
        line[0] = text[0];
        line[n / 2] = text[n / 2];
        line[n - 1] = text[n - 1];
    }
}

/// Writes §5's text of `value` (see [`push_f64`]) at the start of `line`; returns its length.
#[inline]
pub fn format_f64(value: f64, line: &mut [u8; LINE]) -> usize {
    let magnitude = value.abs();
    // Below 2^-25 (most of W.out: the tiny heat-diffusion weights) zmij writes the exponent
    // form, `{:e}`'s text, and no value can be an exact tie (see `NO_TIES_BELOW`).
    if magnitude < NO_TIES_BELOW && magnitude > 0.0 {
        let mut buffer = zmij::Buffer::new();
        let text = buffer.format_finite(value).as_bytes();
        copy_short(text, line);
        return text.len();
    }
    if !value.is_finite() || value == 0.0 {
        let text: &[u8] = if value.is_nan() {
            b"NaN"
        } else if value == f64::INFINITY {
            b"inf"
        } else if value == f64::NEG_INFINITY {
            b"-inf"
        } else if value.is_sign_negative() {
            b"-0"
        } else {
            b"0"
        };
        copy_short(text, line);
        return text.len();
    }
    // Whole numbers below 2^53 (L's values, integral coordinates): `{}` writes the integer,
    // digit for digit (f64s there are at most 1 apart, so no shorter text reads back, and no
    // two texts tie), and itoa is cheaper than a shortest-digit search.
    // (`as` truncates toward zero; `f64::trunc` is a call into libm on baseline x86-64.)
    if magnitude < TWO_TO_53 && (value as i64) as f64 == value {
        let mut buffer = itoa::Buffer::new();
        let text = buffer.format(value as i64).as_bytes();
        copy_short(text, line);
        return text.len();
    }
    let mut buffer = zmij::Buffer::new();
    let text = buffer.format_finite(value).as_bytes();
    // Most texts are already §5's: zmij's exponent form below 1e-5 (`5.2592017182379746e-24`)
    // is `{:e}`'s, and its plain form from 1e-4 on (`0.25`, `0.001234`), when not a whole
    // number (`12340000000.0`), is `{}`'s. Those go out as they are, unless the value could
    // be an exact tie; the rest are taken apart and laid out by `push_rare`.
    if let Some(k) = last_digit_exponent(text, magnitude) {
        if !tie_possible(k, magnitude) {
            copy_short(text, line);
            return text.len();
        }
    }
    let mut out = String::new();
    push_rare(&mut out, value, text);
    copy_short(out.as_bytes(), line);
    out.len()
}

/// §5's text of a finite, nonzero `value` whose zmij text `text` is not already it (or may be
/// an exact tie), appended to `out`.
#[cold]
fn push_rare(out: &mut String, value: f64, text: &[u8]) {
    // zmij writes `[-]d[.ddd]e(+|-)x[x[x]]` (`1e-7`, `5.2592017182379746e-24`) or, for
    // decimal exponents −5 to 15, `[-]ddd.ddd` (`12.34`, `0.001234`, `12340000000.0`). All
    // either layout needs is the significant digits and the decimal point's place (digits
    // before it). The pieces are found by position and copied whole (a pass over every byte
    // was most of this function's work).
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
    let exponent_form = exponent_form(value);
    // At an exact tie two shortest candidates read back to `value`, and zmij and core::fmt
    // (half-up) may choose differently: core::fmt decides. `{}` and `{:e}` take their digits
    // from the same shortest-digit search (core's flt2dec `format_shortest`), so the rule is
    // the same for both forms.
    if is_exact_tie(digits, point, value.abs()) {
        use std::fmt::Write as _;
        let _ = if exponent_form {
            write!(out, "{value:e}")
        } else {
            write!(out, "{value}")
        };
        return;
    }
    let negative = usize::from(value < 0.0);
    if exponent_form {
        push_exponent_form(out, digits, point - 1, negative);
    } else {
        push_plain(out, digits, point, negative);
    }
}

/// 2^-25. An exact tie needs 2·value = t·10^k with t odd; for k < 0 that is value =
/// (t / 5^−k)·2^(k−1), so 5^−k divides t, and t = 2D ± 1 with D at most 17 digits gives
/// 5^−k < 2·10^17, k ≥ −24; the odd integer t / 5^−k is at least 1, so value ≥ 2^(k−1) ≥
/// 2^-25. (For k ≥ 0, value = t·10^k/2 ≥ 1/2.) So no value below 2^-25 is a tie.
const NO_TIES_BELOW: f64 = 2.980_232_238_769_531_2e-8;

/// 2^53: from here on, f64s are 2 or more apart.
const TWO_TO_53: f64 = 9_007_199_254_740_992.0;

/// For a zmij text that is already §5's text of a value of magnitude `magnitude` — the
/// exponent form `[-]d[.ddd]e-x` below 1e-4, or the plain form `[-]ddd.ddd` in [1e-4, 1e16)
/// — the power of ten of its last digit (`1.25e-7`: −9; `0.0125`: −4); None for any other
/// text, and for one whose last digit is a 0 (then the digits are not the shortest list the
/// tie test needs, and the general path decides).
#[inline]
fn last_digit_exponent(text: &[u8], magnitude: f64) -> Option<i32> {
    let n = text.len();
    if magnitude < 1e-4 {
        // `e`, `-`, and one to three digits at the end.
        let e = (n.saturating_sub(5)..n.saturating_sub(2))
            .rev()
            .find(|&k| text[k] == b'e')?;
        if text[e + 1] != b'-' || text[e - 1] == b'0' {
            return None;
        }
        let exponent = text[e + 2..]
            .iter()
            .fold(0i32, |acc, &c| acc * 10 + (c - b'0') as i32);
        // Digits: one before the point, and those between the point and the `e`.
        let body = e - usize::from(text[0] == b'-');
        let fraction = body.saturating_sub(2) as i32;
        Some(-exponent - fraction)
    } else if magnitude < 1e16 {
        // (zmij writes every value below 1e16 from 1e-5 on in plain form: no `e` here.)
        if text[n - 1] == b'0' {
            return None;
        }
        let dot = text.iter().rposition(|&c| c == b'.')?;
        Some(-((n - 1 - dot) as i32))
    } else {
        None
    }
}

/// False when `value` (finite, > 0) cannot lie exactly halfway between two decimals whose
/// last digit is at 10^k: 2·value = (2D ± 1)·10^k needs the power of two of 2·value to be k.
/// The first test of [`is_exact_tie`]; almost every value fails it.
#[inline]
fn tie_possible(k: i32, value: f64) -> bool {
    let bits = value.to_bits();
    let exponent_bits = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1u64 << 52) - 1);
    let (m, e) = if exponent_bits == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1u64 << 52), exponent_bits - 1075)
    };
    m.trailing_zeros() as i32 + e + 1 == k
}

/// Appends `digits` with the decimal point `point` digits in (before them when ≤ 0, zeros
/// after them when past their end), `-` first if `negative`, laid out in a line of zeros and
/// appended at once: one copy into `out` instead of four or five small ones (this was a third
/// of the time of W.out).
#[inline]
fn push_plain(out: &mut String, digits: &[u8], point: i32, negative: usize) {
    let n = digits.len() as i32;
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
    let mut line = [b'0'; LINE];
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

/// Appends `digits` as `{:e}` lays them out: `[-]d[.ddd]e[-]x`, the exponent `exponent` with
/// no `+` and no leading zeros.
#[inline]
fn push_exponent_form(out: &mut String, digits: &[u8], exponent: i32, negative: usize) {
    let mut line = [0u8; LINE];
    let mut at = 0;
    if negative == 1 {
        line[0] = b'-';
        at = 1;
    }
    line[at] = digits[0];
    at += 1;
    if digits.len() > 1 {
        line[at] = b'.';
        line[at + 1..at + digits.len()].copy_from_slice(&digits[1..]);
        at += digits.len();
    }
    line[at] = b'e';
    at += 1;
    if exponent < 0 {
        line[at] = b'-';
        at += 1;
    }
    let magnitude = exponent.unsigned_abs();
    let width = if magnitude >= 100 {
        3
    } else if magnitude >= 10 {
        2
    } else {
        1
    };
    let mut rest = magnitude;
    for k in (0..width).rev() {
        line[at + k] = b'0' + (rest % 10) as u8;
        rest /= 10;
    }
    at += width;
    // SAFETY: `line[..at]` holds only ASCII (`-`, `.`, `e` and digits), so it is valid UTF-8.
    out.push_str(unsafe { std::str::from_utf8_unchecked(&line[..at]) });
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
    use crate::io::text::Place;
    use std::path::Path;

    /// What §5 says the text of `value` is, written out here: Rust's `{}` for 0, non-finite
    /// values and 1e-4 ≤ |value| < 1e16, Rust's `{:e}` otherwise.
    fn spec_text(value: f64) -> String {
        let magnitude = value.abs();
        if value == 0.0 || !value.is_finite() || (1e-4..1e16).contains(&magnitude) {
            format!("{value}")
        } else {
            format!("{value:e}")
        }
    }

    /// Ours must be §5's text bit for bit, and (when finite) read back by the OBJ/BVH
    /// readers' number parser to the same bits.
    fn check(value: f64) {
        let mut ours = String::new();
        push_f64(&mut ours, value);
        assert_eq!(ours, spec_text(value), "bits {:#x}", value.to_bits());
        if value.is_finite() {
            let back = Place::new(Path::new("test.obj"), 1)
                .number(&ours)
                .unwrap_or_else(|e| panic!("'{ours}' does not read back: {e}"));
            assert_eq!(
                back.to_bits(),
                value.to_bits(),
                "'{ours}' reads back as {back:e}, not {value:e}"
            );
        }
    }

    /// The neighbouring f64 below and above `x` (for x > 0).
    fn neighbours(x: f64) -> [f64; 3] {
        [
            f64::from_bits(x.to_bits() - 1),
            x,
            f64::from_bits(x.to_bits() + 1),
        ]
    }

    #[test]
    fn special_and_edge_values_print_as_the_spec_says() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.25,
            5.841255391913258,
            0.0083333,
            7.394515218603181e-44,
            1e-7,
            1.5e-7,
            1e-5,
            9.999e-6,
            -2.5e20,
            1e15,
            1e21,
            1.7976931348623157e308,
            -1.7976931348623157e308,
            5e-324,
            -5e-324,
            2.2250738585072014e-308,
            2.225073858507201e-308,
            123456789012345680.0,
            // Whole numbers each side of 2^53, where the integer path ends.
            9007199254740991.0,
            -9007199254740991.0,
            9007199254740992.0,
            9007199254740994.0,
            4503599627370497.0,
            -6.0,
            // Texts zmij ends in a 0 (`1234.0`, `1e+16`), and a 0 last before `e`.
            1234.5,
            1.0000000000000002,
            1e-10,
            f64::from_bits(1e-10f64.to_bits() + 1),
            f64::from_bits(1e-300f64.to_bits() + 1),
            // Each side of 2^-25, below which no value is an exact tie.
            f64::from_bits(super::NO_TIES_BELOW.to_bits() - 1),
            super::NO_TIES_BELOW,
            f64::from_bits(super::NO_TIES_BELOW.to_bits() + 1),
            0.1 + 0.2,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            // Exact ties, where zmij (half-even) and core::fmt (half-up) choose different
            // digits: …562.25 lies halfway between …562.2 and …562.3 (plain), and
            // 6.1511993408203125e-5 between …0312e-5 and …0313e-5 (exponent form).
            f64::from_bits(0x4317_9085_685d_83c9),
            f64::from_bits(0x3f10_2000_0000_0000),
            f64::from_bits(0x3f10_a000_0000_0000),
            -f64::from_bits(0x3f10_2000_0000_0000),
        ] {
            check(v);
        }
        let mut text = String::new();
        push_f64(&mut text, 7.394515218603181e-44);
        push_f64(&mut text, 1e-5);
        push_f64(&mut text, -2.5e20);
        push_f64(&mut text, 1e16);
        assert_eq!(text, "7.394515218603181e-441e-5-2.5e201e16");
    }

    #[test]
    fn values_around_both_thresholds_print_as_the_spec_says() {
        // 1e-4 and 1e16 and their f64 neighbours each side (a few ulps), both signs.
        for threshold in [1e-4, 1e16] {
            let bits = f64::to_bits(threshold);
            for k in -8i64..=8 {
                let v = f64::from_bits((bits as i64 + k) as u64);
                check(v);
                check(-v);
            }
            for v in neighbours(threshold) {
                check(v);
            }
        }
        let mut below = String::new();
        push_f64(&mut below, f64::from_bits(1e-4f64.to_bits() - 1));
        assert_eq!(below, "9.999999999999999e-5");
        let mut at = String::new();
        push_f64(&mut at, 1e-4);
        assert_eq!(at, "0.0001");
        let mut below = String::new();
        push_f64(&mut below, f64::from_bits(1e16f64.to_bits() - 1));
        assert_eq!(below, "9999999999999998");
    }

    #[test]
    fn subnormals_the_largest_values_and_powers_of_ten_print_as_the_spec_says() {
        for k in 0..2000u64 {
            // The smallest subnormals, the largest ones, and the largest finite values.
            check(f64::from_bits(1 + k));
            check(f64::from_bits(0x000f_ffff_ffff_ffff - k));
            check(f64::from_bits(0x7fef_ffff_ffff_ffff - k));
            check(-f64::from_bits(0x7fef_ffff_ffff_ffff - k));
        }
        for k in -324..=308 {
            let v: f64 = format!("1e{k}").parse().expect("a power of ten");
            for v in neighbours(v) {
                if v > 0.0 && v.is_finite() {
                    check(v);
                    check(-v);
                }
            }
        }
    }

    #[test]
    fn texts_of_every_length_print_as_the_spec_says() {
        // Short and 17-digit significands, every decimal magnitude, both signs.
        for k in 0..330 {
            for significand in [1.0, 1.5, 1.2345678901234567, 9.999999999999998] {
                for sign in [1.0, -1.0] {
                    check(sign * significand * 10f64.powi(-k));
                    check(sign * significand * 10f64.powi(k));
                }
            }
        }
    }

    #[test]
    fn random_bit_patterns_print_as_the_spec_says() {
        // A fixed xorshift sequence: every exponent range, subnormals included.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..2_000_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            check(f64::from_bits(state));
        }
    }

    #[test]
    fn typical_data_values_print_as_the_spec_says() {
        // Six-decimal course data, weights near 0 (tiny heat-diffusion weights) and 1, and
        // integers.
        let mut state = 12345u64;
        for k in 0..300_000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
            check(unit);
            check((unit * 2e7).round() / 1e6 - 10.0);
            check(1.0 - unit * 1e-9);
            check(unit * 1e-3 * 10f64.powi(-(((state >> 3) % 300) as i32)));
            check(k as f64);
        }
    }
}
