//! The distance of §4 from a vertex to a bone: the closest point of the bone's segment and
//! the distance to it, with the arithmetic pinned as the spec writes it. Used by the
//! attachment and by robust's balls.

use glam::DVec3;

/// The closest point q of the bone segment `a`→`b` to `p`, computed exactly as §4 pins it
/// (every later test uses this q, so its bits are part of the contract):
/// `t = clamp(((p − a)·(b − a)) / ((b − a)·(b − a)), 0, 1)`, `q = a + t (b − a)`, each dot
/// product summed x + y + z in that order. The arithmetic is written out here rather than left
/// to glam's `dot` and operators, so that the order is visible and cannot change with glam's
/// internals; Rust never fuses `x * y + z` into a fused multiply-add unless asked (`mul_add`),
/// and nothing here asks. A zero-length bone (b − a = 0, so (b − a)·(b − a) = 0) is the point
/// a; so is a bone so short that (b − a)·(b − a) underflows to 0, where the formula would
/// divide by zero.
pub fn closest_point_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let (abx, aby, abz) = (b.x - a.x, b.y - a.y, b.z - a.z);
    let length2 = abx * abx + aby * aby + abz * abz;
    if length2 == 0.0 {
        return a;
    }
    let (apx, apy, apz) = (p.x - a.x, p.y - a.y, p.z - a.z);
    let t = ((apx * abx + apy * aby + apz * abz) / length2).clamp(0.0, 1.0);
    DVec3::new(a.x + t * abx, a.y + t * aby, a.z + t * abz)
}

/// |p − q|, the distance d of §4: `sqrt(dx·dx + dy·dy + dz·dz)`, summed x + y + z, written out
/// as [`closest_point_on_segment`] is.
pub fn distance(p: DVec3, q: DVec3) -> f64 {
    let (dx, dy, dz) = (p.x - q.x, p.y - q.y, p.z - q.z);
    (dx * dx + dy * dy + dz * dz).sqrt()
}
