//! The default figure's body: an implicit function around the rest-pose skeleton (negative
//! inside), a smooth union of round cones, a flattened torso and an ellipsoid head.

use glam::DVec3;

use super::skeleton::Joints;
use crate::model::motion::Bvh;

/// Width of the smooth union (units): large enough to round the joints into one skin, small
/// enough that the thighs (0.58 apart at the crotch) and the arms stay apart.
const BLEND: f64 = 0.35;
/// A round cone: the convex hull of a sphere of radius `ra` at `a` and one of radius `rb` at
/// `b`, measured after dividing offsets from `a` by `scale` (a flattened cross-section for the
/// torso and the hands).
#[derive(Clone, Copy, Debug)]
struct RoundCone {
    a: DVec3,
    b: DVec3,
    ra: f64,
    rb: f64,
    inverse_scale: DVec3,
}

impl RoundCone {
    fn new(a: DVec3, b: DVec3, ra: f64, rb: f64) -> Self {
        RoundCone {
            a,
            b,
            ra,
            rb,
            inverse_scale: DVec3::ONE,
        }
    }

    fn scaled(self, scale: DVec3) -> Self {
        RoundCone {
            inverse_scale: DVec3::ONE / scale,
            ..self
        }
    }

    /// Signed distance to the round cone (Quilez, "sdRoundCone"; exact when not scaled):
    /// negative inside. Its sides are tangent to both end spheres, so round cones chained
    /// end to end with matching radii join without a crease or a bulge.
    fn value(&self, p: DVec3) -> f64 {
        let pa = (p - self.a) * self.inverse_scale;
        let ba = (self.b - self.a) * self.inverse_scale;
        let l2 = ba.length_squared();
        let rr = self.ra - self.rb;
        let a2 = l2 - rr * rr;
        let il2 = 1.0 / l2;
        let y = pa.dot(ba);
        let z = y - l2;
        let x2 = (pa * l2 - ba * y).length_squared();
        let y2 = y * y * l2;
        let z2 = z * z * l2;
        let k = sign(rr) * rr * rr * x2;
        if sign(z) * a2 * z2 > k {
            // Beyond b: the sphere at b.
            (x2 + z2).sqrt() * il2 - self.rb
        } else if sign(y) * a2 * y2 < k {
            // Before a: the sphere at a.
            (x2 + y2).sqrt() * il2 - self.ra
        } else {
            // The conical side.
            ((x2 * a2 * il2).sqrt() + y * rr) * il2 - self.ra
        }
    }

    fn bounds(&self) -> (DVec3, DVec3) {
        let r = self.ra.max(self.rb) / self.inverse_scale;
        (self.a.min(self.b) - r, self.a.max(self.b) + r)
    }
}

/// GLSL's `sign`: 0 at 0 (Rust's `signum` gives ±1 there, which the round cone must not see).
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// An ellipsoid (the head), as an approximate distance: the radial excess scaled by the
/// smallest radius.
#[derive(Clone, Copy, Debug)]
struct Ellipsoid {
    centre: DVec3,
    radii: DVec3,
}

impl Ellipsoid {
    fn value(&self, p: DVec3) -> f64 {
        ((p - self.centre) / self.radii).length() * self.radii.min_element()
            - self.radii.min_element()
    }
}

/// Polynomial smooth minimum (Quilez): equals `min(a, b)` when they differ by more than `k`,
/// and rounds the crease between them otherwise (always ≤ min, so parts only grow together).
fn smooth_min(a: f64, b: f64, k: f64) -> f64 {
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

/// The implicit body around the rest-pose skeleton: negative inside. Each part is a chain of
/// round cones joined by a plain union (they meet tangentially, so the chain is smooth without
/// help, and a smooth union along it would put a bulging ring at every joint); the parts are
/// joined by a smooth union, which rounds the creases where a limb meets the torso.
pub(super) struct Body {
    parts: Vec<Vec<RoundCone>>,
    head: Ellipsoid,
    /// A box that holds the whole body.
    pub min: DVec3,
    pub max: DVec3,
}

impl Body {
    pub fn new(bvh: &Bvh, j: &Joints) -> Body {
        // Rest positions: offsets summed down the tree (nodes come parents first).
        let mut rest = vec![DVec3::ZERO; bvh.nodes.len()];
        for (i, node) in bvh.nodes.iter().enumerate() {
            rest[i] = node.offset + node.parent.map_or(DVec3::ZERO, |p| rest[p]);
        }
        let up = DVec3::Y;
        // Torso cross-sections are wider than deep.
        let torso = DVec3::new(1.0, 1.0, 0.72);
        let mut parts = vec![
            vec![
                RoundCone::new(rest[j.hips] - 0.2 * up, rest[j.spine], 1.45, 1.3).scaled(torso),
                RoundCone::new(rest[j.spine], rest[j.chest], 1.3, 1.5).scaled(torso),
                RoundCone::new(rest[j.chest], rest[j.chest] + 0.9 * up, 1.5, 1.2).scaled(torso),
            ],
            // Shoulder girdle, from one shoulder joint to the other.
            vec![RoundCone::new(rest[j.arm[1]], rest[j.arm[0]], 0.6, 0.6)],
            vec![RoundCone::new(
                rest[j.neck] - 0.4 * up,
                rest[j.head] + 0.3 * up,
                0.5,
                0.45,
            )],
            // Nose: shows which way the figure faces.
            vec![RoundCone::new(
                rest[j.head] + DVec3::new(0.0, 0.85, 1.0),
                rest[j.head] + DVec3::new(0.0, 0.75, 1.12),
                0.2,
                0.22,
            )],
        ];
        for side in 0..2 {
            let s = if side == 0 { 1.0 } else { -1.0 };
            let heel = rest[j.foot[side]] + DVec3::new(0.0, -0.3, -0.3);
            parts.extend([
                vec![
                    RoundCone::new(rest[j.up_leg[side]], rest[j.leg[side]], 0.85, 0.55),
                    RoundCone::new(rest[j.leg[side]], rest[j.foot[side]], 0.55, 0.37),
                ],
                vec![
                    RoundCone::new(heel, rest[j.toe[side]], 0.4, 0.33),
                    RoundCone::new(rest[j.toe[side]], rest[j.toe_end[side]], 0.33, 0.28),
                ],
                vec![
                    RoundCone::new(rest[j.arm[side]], rest[j.fore_arm[side]], 0.55, 0.42),
                    RoundCone::new(rest[j.fore_arm[side]], rest[j.hand[side]], 0.42, 0.32),
                ],
                // A mitten, palm down: flattened vertically.
                vec![RoundCone::new(
                    rest[j.hand[side]],
                    rest[j.hand_end[side]] - DVec3::new(0.15 * s, 0.0, 0.0),
                    0.38,
                    0.36,
                )
                .scaled(DVec3::new(1.0, 0.6, 1.0))],
            ]);
        }
        let head = Ellipsoid {
            centre: rest[j.head] + DVec3::new(0.0, 1.05, 0.1),
            radii: DVec3::new(0.95, 1.2, 1.05),
        };
        let (mut min, mut max) = (head.centre - head.radii, head.centre + head.radii);
        for cone in parts.iter().flatten() {
            let (lo, hi) = cone.bounds();
            min = min.min(lo);
            max = max.max(hi);
        }
        Body {
            parts,
            head,
            min,
            max,
        }
    }

    pub fn value(&self, p: DVec3) -> f64 {
        let mut value = self.head.value(p);
        for part in &self.parts {
            let part_value = part
                .iter()
                .map(|cone| cone.value(p))
                .fold(f64::INFINITY, f64::min);
            value = smooth_min(value, part_value, BLEND);
        }
        value
    }

    /// `p` moved onto the surface by Newton steps along the gradient.
    pub fn project(&self, mut p: DVec3) -> DVec3 {
        for _ in 0..6 {
            let value = self.value(p);
            if value.abs() < 1e-10 {
                break;
            }
            let g = self.gradient(p);
            let g2 = g.length_squared();
            if g2 < 1e-12 {
                break;
            }
            p -= g * (value / g2);
        }
        p
    }

    /// Central-difference gradient (outward: the value grows outward).
    pub fn gradient(&self, p: DVec3) -> DVec3 {
        const H: f64 = 1e-5;
        let dx = DVec3::new(H, 0.0, 0.0);
        let dy = DVec3::new(0.0, H, 0.0);
        let dz = DVec3::new(0.0, 0.0, H);
        DVec3::new(
            self.value(p + dx) - self.value(p - dx),
            self.value(p + dy) - self.value(p - dy),
            self.value(p + dz) - self.value(p - dz),
        ) / (2.0 * H)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The round cone is the union of the balls along its axis with linearly varying radius
    /// (the convex hull of its end spheres), so outside it its value is the smallest
    /// `|p − c(t)| − r(t)`, and inside it is negative.
    #[test]
    fn round_cone_is_the_distance_to_the_hull_of_its_end_spheres() {
        let cones = [
            RoundCone::new(DVec3::ZERO, DVec3::new(0.0, 4.0, 0.0), 1.0, 0.5),
            RoundCone::new(
                DVec3::new(1.0, 2.0, 3.0),
                DVec3::new(-2.0, 0.5, 3.5),
                0.3,
                0.8,
            ),
            RoundCone::new(DVec3::ZERO, DVec3::X, 0.4, 0.4),
        ];
        for cone in cones {
            let brute = |p: DVec3| {
                (0..=20_000)
                    .map(|k| {
                        let t = k as f64 / 20_000.0;
                        p.distance(cone.a.lerp(cone.b, t)) - (cone.ra + (cone.rb - cone.ra) * t)
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            for i in 0..9 {
                for j in 0..9 {
                    for k in 0..9 {
                        let p = DVec3::new(i as f64, j as f64, k as f64) * 0.9
                            - DVec3::new(3.6, 1.5, 1.0);
                        let expected = brute(p);
                        let value = cone.value(p);
                        if expected > 0.0 {
                            assert!(
                                (value - expected).abs() < 1e-6,
                                "{cone:?} at {p}: expected distance {expected}, found {value}"
                            );
                        } else {
                            assert!(value <= 1e-9, "{cone:?} at {p}: inside, found {value}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn smooth_min_only_touches_values_closer_than_its_width() {
        assert_eq!(smooth_min(1.0, 2.0, 0.5), 1.0);
        assert_eq!(smooth_min(-3.0, 0.0, 0.5), -3.0);
        // Equal values: the crease is rounded by k/4.
        assert!((smooth_min(1.0, 1.0, 0.4) - 0.9).abs() < 1e-12);
    }
}
