//! Exact signs of orient3d on f64 points, and the hit rule of spec §4 decided with them.
//!
//! `orient3d(a, b, c, d)` is the determinant of the rows a − d, b − d, c − d (Shewchuk's
//! convention): positive when d lies below the plane through a, b, c seen with a, b, c
//! counterclockwise, zero when the four points are coplanar. Every f64 is a dyadic rational,
//! so the determinant of the exact inputs has an exact sign, and that is what [`orient3d`]
//! returns:
//!
//! - First Shewchuk's floating-point filter (his stage A), taken from whichever of three
//!   points lets it decide (`orient3d_filter`).
//! - Then, for *plain* inputs (every coordinate 0 or of magnitude in [2^-200, 2^300]), the
//!   `robust` crate's adaptive orient3d (his expansion arithmetic, as far as needed). Its
//!   arithmetic is exact as long as nothing overflows or underflows. Plain coordinates are
//!   multiples of 2^-252, so every difference, tail and product of up to three of them that
//!   the expansions hold is 0 or at least 2^-756 in magnitude (far above the subnormals,
//!   2^-1022), and at most about 2^904 (below the overflow, 2^1024, even after Veltkamp's split
//!   multiplies a factor by 2^27 + 1).
//! - Otherwise (a coordinate like 1e-70 or 1e95: the readers allow magnitudes up to 1e100) in
//!   big integers: every coordinate times 2^1074 is an integer.

use std::cmp::Ordering;

use glam::DVec3;
use num_bigint::BigInt;

/// The smallest nonzero magnitude of a plain coordinate, 2^-200.
pub const PLAIN_MIN: f64 = f64::from_bits((1023 - 200) << 52);
/// The largest magnitude of a plain coordinate, 2^300.
pub const PLAIN_MAX: f64 = f64::from_bits((1023 + 300) << 52);

/// True when `x` is 0 or 2^-200 ≤ |x| ≤ 2^300: a coordinate for which floating-point
/// predicates on differences of such coordinates neither underflow nor overflow (see the
/// module docs).
#[inline(always)]
pub fn is_plain(x: f64) -> bool {
    x == 0.0 || (PLAIN_MIN..=PLAIN_MAX).contains(&x.abs())
}

/// [`is_plain`] for all three coordinates.
#[inline(always)]
pub fn is_plain_point(p: DVec3) -> bool {
    is_plain(p.x) && is_plain(p.y) && is_plain(p.z)
}

/// The exact sign of orient3d(a, b, c, d) (see the module docs). The points must be finite.
pub fn orient3d(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Ordering {
    let plain = [a, b, c, d].into_iter().all(is_plain_point);
    // Shewchuk's floating-point filter taken from d, else from a, else from b (swapping two
    // points flips the sign): a point far from the others (a vertex flung 1e30 away, the
    // others a body's size apart) makes every difference from it large and the filter's bound
    // with it, and the exact arithmetic that follows is long. From a point near the others
    // only the difference to the far one is large. Two far points need a third pivot; with
    // three far, the near one is the outlier and d decides.
    if let Some(sign) = orient3d_filter(a, b, c, d, plain)
        .or_else(|| orient3d_filter(d, b, c, a, plain).map(Ordering::reverse))
        .or_else(|| orient3d_filter(a, d, c, b, plain).map(Ordering::reverse))
    {
        return sign;
    }
    if plain {
        let coord = |p: DVec3| robust::Coord3D {
            x: p.x,
            y: p.y,
            z: p.z,
        };
        let det = robust::orient3d(coord(a), coord(b), coord(c), coord(d));
        // The sign of robust's value is the exact sign; it is never NaN on finite input.
        det.partial_cmp(&0.0).unwrap_or(Ordering::Equal)
    } else {
        orient3d_big(a, b, c, d)
    }
}

/// Shewchuk's error bound for orient3d's first, floating-point stage (`o3derrboundA` of his
/// predicates: (7 + 56ε)ε, ε = 2^-53).
const O3D_ERRBOUND_A: f64 = (7.0 + 56.0 * f64::EPSILON / 2.0) * (f64::EPSILON / 2.0);

/// The largest difference of coordinates the filter takes from points that are not plain,
/// 2^334 (coordinates up to the readers' 1e100).
const FILTER_MAX_DIFFERENCE: f64 = f64::from_bits((1023 + 334) << 52);

/// What the filter adds to its bound for points that are not plain, 2^-730: the error that
/// underflow can add. A product that underflows is off by at most half the smallest subnormal,
/// 2^-1075, and is then multiplied by at most one difference (≤ 2^334); sums and differences
/// that underflow are exact. Six such products: less than 2^-738.
const FILTER_UNDERFLOW_SLACK: f64 = f64::from_bits((1023 - 730) << 52);

/// The sign of orient3d(a, b, c, d) when the determinant computed in f64 exceeds Shewchuk's
/// bound on its rounding error (his stage A, as `robust` computes it first), else `None`.
/// For plain points nothing overflows or underflows (module docs). For others (`plain`
/// false, a mesh in units of 1e-70 or with a vertex at 1e95) it decides only when nothing
/// overflowed (the determinant and the permanent are finite: an infinity or a NaN anywhere
/// reaches one of them), every difference is at most [`FILTER_MAX_DIFFERENCE`], and the
/// determinant clears the bound by [`FILTER_UNDERFLOW_SLACK`] more.
#[inline(always)]
fn orient3d_filter(a: DVec3, b: DVec3, c: DVec3, d: DVec3, plain: bool) -> Option<Ordering> {
    let (ad, bd, cd) = (a - d, b - d, c - d);
    let (bdxcdy, cdxbdy) = (bd.x * cd.y, cd.x * bd.y);
    let (cdxady, adxcdy) = (cd.x * ad.y, ad.x * cd.y);
    let (adxbdy, bdxady) = (ad.x * bd.y, bd.x * ad.y);
    let det = ad.z * (bdxcdy - cdxbdy) + bd.z * (cdxady - adxcdy) + cd.z * (adxbdy - bdxady);
    let permanent = (bdxcdy.abs() + cdxbdy.abs()) * ad.z.abs()
        + (cdxady.abs() + adxcdy.abs()) * bd.z.abs()
        + (adxbdy.abs() + bdxady.abs()) * cd.z.abs();
    let mut bound = O3D_ERRBOUND_A * permanent;
    if !plain {
        let largest = ad
            .abs()
            .max_element()
            .max(bd.abs().max_element())
            .max(cd.abs().max_element());
        if !(det.is_finite() && permanent.is_finite() && largest <= FILTER_MAX_DIFFERENCE) {
            return None;
        }
        bound += FILTER_UNDERFLOW_SLACK;
    }
    if det > bound {
        Some(Ordering::Greater)
    } else if -det > bound {
        Some(Ordering::Less)
    } else {
        None
    }
}

/// `x · 2^1074` as an integer (exact: 2^-1074 is the smallest step of f64).
fn scaled_integer(x: f64) -> BigInt {
    debug_assert!(
        x.is_finite(),
        "exact predicates take finite coordinates, got {x}"
    );
    let bits = x.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as usize;
    let fraction = bits & ((1 << 52) - 1);
    let magnitude = if exponent == 0 {
        BigInt::from(fraction)
    } else {
        BigInt::from(fraction | (1 << 52)) << (exponent - 1)
    };
    if x.is_sign_negative() {
        -magnitude
    } else {
        magnitude
    }
}

/// orient3d in big integers: slow (allocations) and exact for every finite input.
fn orient3d_big(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Ordering {
    let scaled = |p: DVec3| p.to_array().map(scaled_integer);
    let [a, b, c, d] = [a, b, c, d].map(scaled);
    let row = |p: &[BigInt; 3]| -> [BigInt; 3] { std::array::from_fn(|k| &p[k] - &d[k]) };
    let ([ax, ay, az], [bx, by, bz], [cx, cy, cz]) = (row(&a), row(&b), row(&c));
    let det = &az * (&bx * &cy - &cx * &by)
        + &bz * (&cx * &ay - &ax * &cy)
        + &cz * (&ax * &by - &bx * &ay);
    // The sign of the determinant as an ordering against 0.
    match det.sign() {
        num_bigint::Sign::Minus => Ordering::Less,
        num_bigint::Sign::NoSign => Ordering::Equal,
        num_bigint::Sign::Plus => Ordering::Greater,
    }
}

/// The hit rule of §4, exactly: the open segment p→q meets the closed triangle abc when
/// orient3d(a,b,c,p) and orient3d(a,b,c,q) have strictly opposite signs (p and q strictly on
/// either side of the plane: a segment in the plane, parallel to it, or ending on it does not
/// hit) and orient3d(p,q,a,b), orient3d(p,q,b,c), orient3d(p,q,c,a) are all ≥ 0 or all ≤ 0
/// (the line through p and q passes through the closed triangle, edges and corners included).
/// A degenerate (zero-area) triangle has orient3d(a,b,c,·) = 0 everywhere and hits nothing.
pub fn segment_hits_triangle(p: DVec3, q: DVec3, [a, b, c]: &[DVec3; 3]) -> bool {
    let (side_p, side_q) = (orient3d(*a, *b, *c, p), orient3d(*a, *b, *c, q));
    if side_p == Ordering::Equal || side_q == Ordering::Equal || side_p == side_q {
        return false;
    }
    let edges = [
        orient3d(p, q, *a, *b),
        orient3d(p, q, *b, *c),
        orient3d(p, q, *c, *a),
    ];
    !(edges.contains(&Ordering::Less) && edges.contains(&Ordering::Greater))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn xorshift(state: &mut u64) -> u64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        *state
    }

    /// A point of the grid {−2, …, 2}³ scaled by `scale` (a power of two: exact).
    fn grid_point(state: &mut u64, scale: f64) -> DVec3 {
        let mut coordinate = || ((xorshift(state) % 5) as f64 - 2.0) * scale;
        DVec3::new(coordinate(), coordinate(), coordinate())
    }

    /// The determinant of small integer points in i64, for reference.
    fn orient3d_integer(points: [DVec3; 4]) -> Ordering {
        let [a, b, c, d] = points.map(|p| p.to_array().map(|x| x as i64));
        let r = |p: [i64; 3]| [p[0] - d[0], p[1] - d[1], p[2] - d[2]];
        let ([ax, ay, az], [bx, by, bz], [cx, cy, cz]) = (r(a), r(b), r(c));
        (az * (bx * cy - cx * by) + bz * (cx * ay - ax * cy) + cz * (ax * by - bx * ay)).cmp(&0)
    }

    #[test]
    fn plain_range_is_what_the_module_says() {
        assert_eq!(PLAIN_MIN, 2f64.powi(-200));
        assert_eq!(PLAIN_MAX, 2f64.powi(300));
        assert!(is_plain(0.0) && is_plain(-0.0) && is_plain(1.0) && is_plain(-1e90));
        assert!(!is_plain(1e-70) && !is_plain(-1e95) && !is_plain(f64::MIN_POSITIVE));
    }

    #[test]
    fn both_ways_agree_with_integer_determinants_on_a_grid() {
        // A small grid: coplanar and collinear quadruples are frequent.
        let mut state = 0x0123_4567_89AB_CDEFu64;
        let mut zeros = 0;
        for _ in 0..20_000 {
            let points: [DVec3; 4] = std::array::from_fn(|_| grid_point(&mut state, 1.0));
            let expected = orient3d_integer(points);
            let [a, b, c, d] = points;
            assert_eq!(orient3d(a, b, c, d), expected, "robust on {points:?}");
            assert_eq!(
                orient3d_big(a, b, c, d),
                expected,
                "big integers on {points:?}"
            );
            zeros += usize::from(expected == Ordering::Equal);
        }
        assert!(
            zeros > 2_000,
            "only {zeros} coplanar quadruples: the test is too easy"
        );
    }

    #[test]
    fn tiny_and_huge_coordinates_keep_the_sign_of_the_unscaled_points() {
        // orient3d(s·a, s·b, s·c, s·d) = s³·orient3d(a, b, c, d): scaling by a power of two is
        // exact, so the sign must not change. At 2^-1000 (and with a nudge of the smallest
        // subnormal) Shewchuk's products underflow; at 2^320 they overflow.
        let mut state = 0xDEAD_BEEF_0BAD_F00Du64;
        for scale in [2f64.powi(-1000), 2f64.powi(-300), 2f64.powi(320)] {
            for _ in 0..2_000 {
                let points: [DVec3; 4] = std::array::from_fn(|_| grid_point(&mut state, 1.0));
                let expected = orient3d_integer(points);
                let [a, b, c, d] = points.map(|p| p * scale);
                assert_eq!(
                    orient3d(a, b, c, d),
                    expected,
                    "{points:?} scaled by {scale:e}"
                );
            }
        }
        // A plane through the origin and a point one subnormal step above it.
        let tiny = f64::from_bits(1);
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        assert_eq!(
            orient3d(a, b, c, DVec3::new(0.3, 0.3, tiny)),
            Ordering::Less
        );
        assert_eq!(
            orient3d(a, b, c, DVec3::new(0.3, 0.3, -tiny)),
            Ordering::Greater
        );
        assert_eq!(
            orient3d(a, b, c, DVec3::new(0.3, 0.3, 0.0)),
            Ordering::Equal
        );
    }

    #[test]
    fn a_point_far_from_the_other_three_keeps_the_exact_sign() {
        // Points a body's size apart, one to three of them flung about 1e30 away (a broken
        // transform in a character's file): the filter taken from a far point cannot decide,
        // one taken from a near point can, with the sign flipped for the swap (from a when d
        // is far, from b when d and a are). The points lie in one plane (z = 0) a third of the
        // time: the determinant is exactly 0.
        let mut state = 0x0123_4567_89AB_CDEFu64;
        let coordinate = |state: &mut u64| (xorshift(state) % (1 << 20)) as f64 / 1024.0;
        let (mut swapped, mut from_b, mut zeros) = (0, 0, 0);
        for k in 0..8_000 {
            let flat = k % 3 == 0;
            let mut points: [DVec3; 4] = std::array::from_fn(|_| {
                let z = if flat { 0.0 } else { coordinate(&mut state) };
                DVec3::new(coordinate(&mut state), coordinate(&mut state), z)
            });
            // d alone, d and a, or d, a and b far (each a quarter, an eighth, a sixteenth of
            // the cases), else a, b or c alone.
            let far: &[usize] = match k % 16 {
                15 => &[3, 0, 1],
                7 => &[3, 0],
                3 | 11 => &[3],
                other => &[[0, 1, 2][other % 3]],
            };
            for &f in far {
                points[f] = points[f] * 2f64.powi(100) + DVec3::new(0.5, -0.25, 0.0);
            }
            let [a, b, c, d] = points;
            let expected = orient3d_big(a, b, c, d);
            assert_eq!(orient3d(a, b, c, d), expected, "{points:?}");
            if expected != Ordering::Equal && orient3d_filter(a, b, c, d, true).is_none() {
                swapped += 1;
                from_b += usize::from(orient3d_filter(d, b, c, a, true).is_none());
            }
            zeros += usize::from(expected == Ordering::Equal);
        }
        assert!(
            swapped > 900 && from_b > 250 && zeros > 2_000,
            "the test is too easy: {swapped} decided after a swap ({from_b} from b), {zeros} coplanar"
        );
    }

    #[test]
    fn points_that_are_not_plain_keep_the_exact_sign_and_the_filter_decides_most() {
        // A mesh in units of about 1e-72 (2^-240), two whose products come near the underflow
        // (2^-340, 2^-400), one at 2^320 (up to 2^330, near the readers' 1e100) and a body a
        // thousand units across with a vertex at about 1e98: against big integers. The filter
        // must decide most of the first, the fourth and the last (the program's speed there),
        // and none near the underflow, where its determinants lie below the slack.
        let mut state = 0x5EED_0FBA_DCAF_E123u64;
        let coordinate = |state: &mut u64| (xorshift(state) % (1 << 20)) as f64 / 1024.0;
        for (scale, far, decided_share) in [
            (2f64.powi(-240), None, 0.9..=1.0),
            (2f64.powi(-340), None, 0.0..=0.0),
            (2f64.powi(-400), None, 0.0..=0.0),
            (2f64.powi(320), None, 0.9..=1.0),
            (1.0, Some(2f64.powi(316)), 0.9..=1.0),
        ] {
            let (mut decided, mut nonzero) = (0, 0);
            for k in 0..3_000 {
                let flat = k % 3 == 0;
                let mut points: [DVec3; 4] = std::array::from_fn(|_| {
                    let z = if flat { 0.0 } else { coordinate(&mut state) };
                    DVec3::new(coordinate(&mut state), coordinate(&mut state), z) * scale
                });
                if let Some(far) = far {
                    points[k % 4] *= far;
                }
                let [a, b, c, d] = points;
                let expected = orient3d_big(a, b, c, d);
                assert_eq!(orient3d(a, b, c, d), expected, "{points:?}");
                if expected != Ordering::Equal {
                    nonzero += 1;
                    let any = orient3d_filter(a, b, c, d, false)
                        .or_else(|| orient3d_filter(d, b, c, a, false))
                        .or_else(|| orient3d_filter(a, d, c, b, false));
                    decided += usize::from(any.is_some());
                }
            }
            let share = decided as f64 / nonzero as f64;
            assert!(
                decided_share.contains(&share),
                "scale {scale:e}, far {far:?}: the filter decided {decided} of {nonzero}, \
                 expected a share in {decided_share:?}"
            );
        }
    }

    #[test]
    fn an_underflowed_product_does_not_decide_the_filter() {
        // d = 0, a = (1.25·2^(e−537), 0, 2^e), b = (1.4·2^-537, 0, 1), c = (0, 2^-537, 0):
        // det = 2^e·(1.4·2^-1074) − 1.25·2^(e−1074) > 0, but in f64 the product 1.4·2^-1074
        // underflows to 2^-1074 and the computed determinant is −0.25·2^(e−1074). With e = 60
        // only the underflow slack stops the filter; with e = 400 the error is 2^400 times the
        // underflow's, and only the cap on the differences does.
        for e in [60, 400] {
            let (a, b, c, d) = (
                DVec3::new(1.25 * 2f64.powi(e - 537), 0.0, 2f64.powi(e)),
                DVec3::new(1.4 * 2f64.powi(-537), 0.0, 1.0),
                DVec3::new(0.0, 2f64.powi(-537), 0.0),
                DVec3::ZERO,
            );
            assert_eq!(orient3d_big(a, b, c, d), Ordering::Greater, "e = {e}");
            assert_eq!(orient3d(a, b, c, d), Ordering::Greater, "e = {e}");
        }
    }

    #[test]
    fn hit_rule_on_the_unit_triangle() {
        let triangle = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let hits = |p: [f64; 3], q: [f64; 3]| {
            segment_hits_triangle(DVec3::from(p), DVec3::from(q), &triangle)
        };
        assert!(hits([0.25, 0.25, 1.0], [0.25, 0.25, -1.0]), "interior");
        assert!(hits([0.5, 0.5, 1.0], [0.5, 0.5, -1.0]), "edge x + y = 1");
        assert!(hits([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]), "corner");
        assert!(!hits([0.6, 0.6, 1.0], [0.6, 0.6, -1.0]), "outside");
        assert!(
            !hits([0.25, 0.25, 1.0], [0.25, 0.25, 0.0]),
            "ends on it (λ = 1)"
        );
        assert!(
            !hits([0.25, 0.25, 0.0], [0.25, 0.25, 1.0]),
            "starts on it (λ = 0)"
        );
        assert!(!hits([-1.0, 0.25, 0.0], [2.0, 0.25, 0.0]), "in its plane");
        assert!(!hits([-1.0, 0.25, 0.5], [2.0, 0.25, 0.5]), "parallel above");
        let degenerate = [DVec3::ZERO, DVec3::X, DVec3::X * 2.0];
        assert!(!segment_hits_triangle(
            DVec3::new(0.5, 0.0, 1.0),
            DVec3::new(0.5, 0.0, -1.0),
            &degenerate
        ));
    }
}
