//! The visibility of spec §4 decided exactly: hand-made segments through shared
//! edges and corners, beside an edge by one ulp, nearly parallel to a triangle, ending on one
//! and lying in its plane, all through the tree (`Occluders::blocked`); and a brute-force
//! comparison of every vertex–bone pair of generated grid meshes with an independent reading
//! of §4 in exact rational arithmetic (big integers), S, C and h rows included.

use std::path::Path;

use glam::DVec3;
use num_bigint::BigInt;
use personviewer::io::bvh::parse_bvh;
use personviewer::io::obj::parse_obj;
use personviewer::model::skeleton::Skeleton;
use personviewer::rig::occlusion::Occluders;
use personviewer::rig::{rig, TIE_TOLERANCE};

/// A query vertex that is no vertex of the test meshes: no triangle is skipped for it.
const OUTSIDE: u32 = u32::MAX;

fn xorshift(state: &mut u64) -> u64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state
}

/// 2^-52: the ulp of numbers in [1, 2).
const ULP: f64 = f64::EPSILON;

/// A coordinate with a full 52-bit fraction in [1.25, 1.75).
fn messy(state: &mut u64) -> f64 {
    1.25 + (xorshift(state) >> 13) as f64 * ULP
}

/// A multiple of 2^-52 near `x` (|x| < 0.2): a point in [1, 2)³ plus such an offset is exact.
fn on_ulp_grid(x: f64) -> f64 {
    (x / ULP).round() * ULP
}

fn offset(v: DVec3) -> DVec3 {
    v.map(on_ulp_grid)
}

/// A random direction of length about `length`, on the 2^-52 grid.
fn random_offset(state: &mut u64, length: f64) -> DVec3 {
    let mut c = || (xorshift(state) >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
    let v = DVec3::new(c(), c(), c());
    offset(v.normalize() * length)
}

/// Two unit vectors orthogonal to each other and to `n`.
fn basis(n: DVec3) -> (DVec3, DVec3) {
    let n = n.normalize();
    let u = n.any_orthonormal_vector();
    (u, n.cross(u))
}

/// Möller–Trumbore in plain f64 with no tolerance: what a rounding test would say, to show
/// that the hand-made cases are ones rounding gets wrong.
fn naive_hit(p: DVec3, q: DVec3, [a, b, c]: [DVec3; 3]) -> bool {
    let (e1, e2, dir) = (b - a, c - a, q - p);
    let pvec = dir.cross(e2);
    let det = e1.dot(pvec);
    if det == 0.0 {
        return false;
    }
    let s = p - a;
    let beta = s.dot(pvec) / det;
    let qvec = s.cross(e1);
    let gamma = dir.dot(qvec) / det;
    let lambda = e2.dot(qvec) / det;
    beta >= 0.0 && gamma >= 0.0 && beta + gamma <= 1.0 && lambda > 0.0 && lambda < 1.0
}

/// The tree over `triangles` (corner points, each triangle its own three vertices).
fn occluders(triangles: &[[DVec3; 3]]) -> Occluders {
    let positions: Vec<DVec3> = triangles.iter().flatten().copied().collect();
    let indices: Vec<[u32; 3]> = (0..triangles.len() as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    Occluders::new(&positions, &indices)
}

/// Whether the open segment p→q is blocked by each triangle alone and by all of them.
fn blocked_each_and_all(p: DVec3, q: DVec3, triangles: &[[DVec3; 3]]) -> (Vec<bool>, bool) {
    let each = triangles
        .iter()
        .map(|t| occluders(std::slice::from_ref(t)).blocked(OUTSIDE, p, q))
        .collect();
    (each, occluders(triangles).blocked(OUTSIDE, p, q))
}

#[test]
fn segment_through_the_shared_edge_of_two_triangles_hits_both() {
    // Edge A–C with the exact midpoint X (A = X − Δ, C = X + Δ), triangles ABC and ACD on
    // either side, nearly coplanar; the segment crosses at X at λ = 1/2 or 1/3.
    let mut state = 0x1111_2222_3333_4444u64;
    let mut naive_cracks = 0;
    for k in 0..5_000 {
        let x = DVec3::new(messy(&mut state), messy(&mut state), messy(&mut state));
        let half_edge = random_offset(&mut state, 0.1);
        let (a, c) = (x - half_edge, x + half_edge);
        let n = random_offset(&mut state, 1.0).cross(half_edge).normalize();
        let across = n.cross(half_edge).normalize();
        let b = x + offset(across * 0.08 + half_edge * 0.3);
        let d = x + offset(-across * 0.07 - half_edge * 0.2 + n * 0.003);
        let normal = offset(n * 0.05);
        let (p, q) = if k % 2 == 0 {
            (x + normal, x - normal)
        } else {
            (x + normal, x - normal * 2.0)
        };
        let triangles = [[a, b, c], [a, c, d]];
        let (each, all) = blocked_each_and_all(p, q, &triangles);
        assert_eq!(
            (each.as_slice(), all),
            ([true, true].as_slice(), true),
            "segment {p} → {q} through the midpoint {x} of the shared edge {a}–{c}: \
             expected a hit on both triangles (closed) and on the pair"
        );
        naive_cracks += usize::from(!triangles.iter().any(|&t| naive_hit(p, q, t)));
    }
    // Not a check of the program: that these cases are ones where rounding lets a segment
    // slip through the crack between the two triangles (else the test would prove little).
    assert!(
        naive_cracks > 300,
        "a rounding test slipped through only {naive_cracks} of 5000 shared edges"
    );
}

#[test]
fn segment_through_a_corner_shared_by_two_three_or_six_triangles_hits_each() {
    let mut state = 0x9999_8888_7777_6666u64;
    for fan in [2, 3, 6] {
        let mut naive_cracks = 0;
        for k in 0..2_000 {
            let x = DVec3::new(messy(&mut state), messy(&mut state), messy(&mut state));
            let n = random_offset(&mut state, 1.0).normalize();
            let (u, v) = basis(n);
            let ring: Vec<DVec3> = (0..6)
                .map(|j| {
                    let angle = std::f64::consts::TAU * j as f64 / 6.0 + 0.3 * (k % 5) as f64;
                    let tilt = 0.01 * ((j * 7 + k) % 5) as f64 - 0.02;
                    x + offset((u * angle.cos() + v * angle.sin()) * 0.1 + n * tilt)
                })
                .collect();
            let triangles: Vec<[DVec3; 3]> = match fan {
                // Two triangles that share only the corner (a bow tie).
                2 => vec![[x, ring[0], ring[1]], [x, ring[3], ring[4]]],
                // Closed fans around the corner, every sector covered.
                3 => (0..3)
                    .map(|j| [x, ring[2 * j], ring[(2 * j + 2) % 6]])
                    .collect(),
                _ => (0..6).map(|j| [x, ring[j], ring[(j + 1) % 6]]).collect(),
            };
            let normal = offset(n * 0.05);
            let (p, q) = (x + normal, x - normal * if k % 2 == 0 { 1.0 } else { 2.0 });
            let (each, all) = blocked_each_and_all(p, q, &triangles);
            assert!(
                each.iter().all(|&hit| hit) && all,
                "segment {p} → {q} through the corner {x} of {fan} triangles: expected a hit \
                 on every one and on all together, got {each:?} and {all}"
            );
            naive_cracks += usize::from(!triangles.iter().any(|&t| naive_hit(p, q, t)));
        }
        assert!(
            naive_cracks > 40,
            "a rounding test missed all {fan} triangles at their corner in only {naive_cracks} \
             of 2000 cases"
        );
    }
}

#[test]
fn segment_one_ulp_beside_a_shared_edge_hits_only_the_triangle_on_its_side() {
    // The shared-edge case with the segment moved by 2^-52 (one ulp of every coordinate)
    // along the axis that points most across the edge towards B: it now crosses the plane
    // about 1e-16 inside ABC and outside ACD.
    let mut state = 0xABAB_CDCD_EFEF_0101u64;
    for _ in 0..5_000 {
        let x = DVec3::new(messy(&mut state), messy(&mut state), messy(&mut state));
        let half_edge = random_offset(&mut state, 0.1);
        let (a, c) = (x - half_edge, x + half_edge);
        let n = random_offset(&mut state, 1.0).cross(half_edge).normalize();
        let across = n.cross(half_edge).normalize();
        let b = x + offset(across * 0.08);
        let d = x - offset(across * 0.08);
        let normal = offset(n * 0.05);
        let axis = across.abs().max_position();
        let mut shift = DVec3::ZERO;
        shift[axis] = ULP.copysign(across[axis]);
        let (p, q) = (x + normal + shift, x - normal + shift);
        let (each, all) = blocked_each_and_all(p, q, &[[a, b, c], [a, c, d]]);
        assert_eq!(
            (each.as_slice(), all),
            ([true, false].as_slice(), true),
            "segment {p} → {q}, one ulp from the edge {a}–{c} towards {b}: expected a hit on \
             that side's triangle only"
        );
    }
}

/// A triangle in the plane z = 1 with messy x and y, and an interior point X of it (the
/// midpoint of the median from A), exact.
fn flat_triangle(state: &mut u64) -> ([DVec3; 3], DVec3) {
    let x = DVec3::new(messy(state), messy(state), 1.0);
    let flat = |v: DVec3| DVec3::new(v.x, v.y, 0.0);
    let b = flat(random_offset(state, 0.1)) * 2.0;
    let c = flat(random_offset(state, 0.1)) * 2.0;
    // M = X + (b + c)/2 and A = X − (b + c)/2: X is the midpoint of A and M, M of B and C.
    let m = (b + c) / 2.0;
    ([x - m, x + b, x + c], x)
}

#[test]
fn nearly_parallel_segment_that_crosses_hits() {
    // Crossing the plane z = 1 over a run of about 0.8 while dropping 2^-51: |det| is about
    // 1e-16 of the lengths' product, which a "nearly parallel" tolerance calls parallel.
    let mut state = 0x0246_8ACE_1357_9BDFu64;
    for _ in 0..1_000 {
        let (triangle, x) = flat_triangle(&mut state);
        let run = offset(DVec3::new(0.3, 0.2, 0.0) + random_offset(&mut state, 0.05));
        let run = DVec3::new(run.x, run.y, ULP);
        let (p, q) = (x + run, x - run);
        assert!(
            occluders(&[triangle]).blocked(OUTSIDE, p, q),
            "segment {p} → {q} crossing the plane z = 1 at {x} inside {triangle:?}: expected a hit"
        );
        // Moved to pass beside the triangle (over it by 1/3 of its size): a miss.
        let far = DVec3::new(0.5, 0.5, 0.0);
        assert!(
            !occluders(&[triangle]).blocked(OUTSIDE, p + far, q + far),
            "segment {} → {} beside {triangle:?}: expected a miss",
            p + far,
            q + far
        );
    }
}

#[test]
fn segment_ending_on_a_triangle_or_lying_in_its_plane_does_not_hit() {
    let mut state = 0x1357_2468_1357_2468u64;
    for _ in 0..1_000 {
        let (triangle, x) = flat_triangle(&mut state);
        let tree = occluders(&[triangle]);
        let up = DVec3::new(0.01, -0.02, 0.25);
        // λ = 1 exactly on the triangle (the segment is open), from either side.
        assert!(
            !tree.blocked(OUTSIDE, x + up, x),
            "segment ending at {x} on {triangle:?}: expected no hit"
        );
        assert!(
            !tree.blocked(OUTSIDE, x - up, x),
            "from below, ending at {x}"
        );
        // Through the same point it does hit (so the test is about the end, not the point).
        assert!(
            tree.blocked(OUTSIDE, x + up, x - up),
            "through {x}: expected a hit"
        );
        // In the plane z = 1, across the triangle: parallel, no hit.
        let across = DVec3::new(0.6, 0.3, 0.0);
        assert!(
            !tree.blocked(OUTSIDE, x - across, x + across),
            "segment in the plane of {triangle:?} through {x}: expected no hit"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Brute force in exact arithmetic.

/// Exact values of a generated case as integers: every coordinate times 2^shift.
struct Fixed {
    shift: i32,
}

impl Fixed {
    /// The smallest shift that makes every value an integer.
    fn for_values(values: impl Iterator<Item = f64>) -> Fixed {
        let shift = values
            .filter(|x| *x != 0.0)
            .map(|x| {
                let bits = x.to_bits();
                let exponent = ((bits >> 52) & 0x7ff) as i32;
                let mantissa = if exponent == 0 {
                    bits & ((1 << 52) - 1)
                } else {
                    (bits & ((1 << 52) - 1)) | (1 << 52)
                };
                let e = if exponent == 0 {
                    -1074
                } else {
                    exponent - 1075
                };
                -(e + mantissa.trailing_zeros() as i32)
            })
            .max()
            .unwrap_or(0)
            .max(0);
        Fixed { shift }
    }

    fn int(&self, x: f64) -> BigInt {
        if x == 0.0 {
            return BigInt::ZERO;
        }
        let bits = x.to_bits();
        let exponent = ((bits >> 52) & 0x7ff) as i32;
        let fraction = bits & ((1 << 52) - 1);
        let (mantissa, e) = if exponent == 0 {
            (fraction, -1074)
        } else {
            (fraction | (1 << 52), exponent - 1075)
        };
        let (mantissa, e) = (
            mantissa >> mantissa.trailing_zeros(),
            e + mantissa.trailing_zeros() as i32,
        );
        let up = e + self.shift;
        assert!(up >= 0, "{x} is not a multiple of 2^-{}", self.shift);
        let magnitude = BigInt::from(mantissa) << up as usize;
        if x < 0.0 {
            -magnitude
        } else {
            magnitude
        }
    }

    fn point(&self, p: DVec3) -> [BigInt; 3] {
        [self.int(p.x), self.int(p.y), self.int(p.z)]
    }
}

fn sub(a: &[BigInt; 3], b: &[BigInt; 3]) -> [BigInt; 3] {
    [&a[0] - &b[0], &a[1] - &b[1], &a[2] - &b[2]]
}

/// det of the 3×3 matrix with columns c0, c1, c2.
fn det3(c0: &[BigInt; 3], c1: &[BigInt; 3], c2: &[BigInt; 3]) -> BigInt {
    &c0[0] * (&c1[1] * &c2[2] - &c1[2] * &c2[1]) - &c1[0] * (&c0[1] * &c2[2] - &c0[2] * &c2[1])
        + &c2[0] * (&c0[1] * &c1[2] - &c0[2] * &c1[1])
}

/// How the exact test met a triangle.
#[derive(PartialEq)]
enum Contact {
    None,
    Interior,
    /// On an edge or a corner of the closed triangle.
    Boundary,
}

/// §4 read literally, in rationals: p + λ(q − p) = a + β(b − a) + γ(c − a) solved by
/// Cramer's rule (β = D1/D0, γ = D2/D0, λ = D3/D0, all exact), a hit when D0 ≠ 0 (not
/// parallel), β ≥ 0, γ ≥ 0, β + γ ≤ 1 and 0 < λ < 1.
fn exact_contact(p: &[BigInt; 3], q: &[BigInt; 3], [a, b, c]: &[[BigInt; 3]; 3]) -> Contact {
    let (e1, e2, back, s) = (sub(b, a), sub(c, a), sub(p, q), sub(p, a));
    let d0 = det3(&e1, &e2, &back);
    if d0 == BigInt::ZERO {
        return Contact::None;
    }
    let negative = d0 < BigInt::ZERO;
    let signed = |x: BigInt| if negative { -x } else { x };
    let whole = signed(d0.clone());
    let beta = signed(det3(&s, &e2, &back));
    let gamma = signed(det3(&e1, &s, &back));
    let lambda = signed(det3(&e1, &e2, &s));
    let zero = BigInt::ZERO;
    let sum = &beta + &gamma;
    if beta < zero || gamma < zero || sum > whole || lambda <= zero || lambda >= whole {
        return Contact::None;
    }
    if beta == zero || gamma == zero || sum == whole {
        Contact::Boundary
    } else {
        Contact::Interior
    }
}

/// §4's q, written out here (not the rig's function): t = clamp(((v − a)·(b − a)) /
/// ((b − a)·(b − a)), 0, 1), q = a + t(b − a), dots summed x + y + z.
fn closest_point(v: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = [b.x - a.x, b.y - a.y, b.z - a.z];
    let av = [v.x - a.x, v.y - a.y, v.z - a.z];
    let length2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
    if length2 == 0.0 {
        return a;
    }
    let t = ((av[0] * ab[0] + av[1] * ab[1] + av[2] * ab[2]) / length2).clamp(0.0, 1.0);
    DVec3::new(a.x + t * ab[0], a.y + t * ab[1], a.z + t * ab[2])
}

fn distance(p: DVec3, q: DVec3) -> f64 {
    let d = [p.x - q.x, p.y - q.y, p.z - q.z];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// A generated case: OBJ and BVH text on a small grid, coordinates k·scale + shift.
fn grid_case(seed: u64, scale: f64, shift: f64) -> (String, String) {
    let mut state = seed;
    let coordinate = |state: &mut u64| ((xorshift(state) % 5) as f64 - 2.0) * scale + shift;
    let vertices = 48;
    let mut obj = String::new();
    for _ in 0..vertices {
        let p = [
            coordinate(&mut state),
            coordinate(&mut state),
            coordinate(&mut state),
        ];
        obj.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for _ in 0..70 {
        let mut corners = [0u64; 3];
        loop {
            for c in &mut corners {
                *c = 1 + xorshift(&mut state) % vertices;
            }
            if corners[0] != corners[1] && corners[1] != corners[2] && corners[0] != corners[2] {
                break;
            }
        }
        obj.push_str(&format!("f {} {} {}\n", corners[0], corners[1], corners[2]));
    }
    // Three chains from a root on the grid: axis-aligned bones of length 1, 2 or 4 (so that
    // the closest points are exact: t = k/length) and one diagonal bone per chain (closest
    // points with full 52-bit fractions).
    let axis = |state: &mut u64| {
        let mut o = [0.0; 3];
        o[(xorshift(state) % 3) as usize] =
            [1.0, 2.0, 4.0, -1.0, -2.0][(xorshift(state) % 5) as usize];
        o
    };
    let root = [
        coordinate(&mut state),
        coordinate(&mut state),
        coordinate(&mut state),
    ];
    let mut bvh = format!(
        "HIERARCHY\nROOT root\n{{\n\tOFFSET {} {} {}\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n",
        root[0], root[1], root[2]
    );
    let mut joints = 0;
    for chain in 0..3 {
        let offsets = [
            axis(&mut state),
            axis(&mut state),
            [1.0, [1.0, -1.0][chain % 2], [2.0, 0.0, -1.0][chain]],
        ];
        for (k, o) in offsets.iter().enumerate() {
            let indent = "\t".repeat(k + 1);
            bvh.push_str(&format!(
                "{indent}JOINT j{chain}{k}\n{indent}{{\n{indent}\tOFFSET {} {} {}\n{indent}\tCHANNELS 3 Zrotation Yrotation Xrotation\n",
                o[0] * scale,
                o[1] * scale,
                o[2] * scale
            ));
            joints += 1;
        }
        let end = axis(&mut state);
        bvh.push_str(&format!(
            "\t\t\t\tEnd Site\n\t\t\t\t{{\n\t\t\t\t\tOFFSET {} {} {}\n\t\t\t\t}}\n",
            end[0] * scale,
            end[1] * scale,
            end[2] * scale
        ));
        for k in (0..3).rev() {
            bvh.push_str(&format!("{}}}\n", "\t".repeat(k + 1)));
        }
    }
    bvh.push_str("}\nMOTION\nFrames: 1\nFrame Time: 0.04\n");
    let values = vec!["0"; 6 + 3 * joints];
    bvh.push_str(&values.join(" "));
    bvh.push('\n');
    (obj, bvh)
}

/// Totals over the generated cases, to show that they are not trivial.
#[derive(Default)]
struct Seen {
    pairs: usize,
    blocked: usize,
    /// Triangle contacts on an edge or a corner (the exact test's hard cases).
    boundary_contacts: usize,
    /// Pairs blocked by edge or corner contacts alone.
    blocked_by_boundary_only: usize,
    /// Pairs whose closest point has more than 20 bits after the binary point (from a
    /// diagonal bone).
    messy_points: usize,
}

fn check_case(seed: u64, scale: f64, shift: f64, seen: &mut Seen) {
    let (obj, bvh) = grid_case(seed, scale, shift);
    let mesh = parse_obj(Path::new("grid.obj"), &obj).expect("the generated mesh is valid OBJ");
    let motion = parse_bvh(Path::new("grid.bvh"), &bvh).expect("the generated BVH is valid");
    let skeleton = Skeleton::new(&motion);
    let rigged = rig(&mesh, &skeleton, &mut |_| {}).expect("the generated case rigs");
    let triangles = mesh.triangles();
    let tree = Occluders::new(&mesh.positions, &triangles);
    let bones = skeleton.bones.len();
    let case = format!("case seed {seed:#x}, scale {scale}, shift {shift}");

    // Every closest point, then one integer scale for every value of the case.
    let points: Vec<Vec<DVec3>> = mesh
        .positions
        .iter()
        .map(|&v| {
            skeleton
                .bones
                .iter()
                .map(|bone| closest_point(v, bone.head, bone.tail))
                .collect()
        })
        .collect();
    let fixed = Fixed::for_values(
        mesh.positions
            .iter()
            .chain(points.iter().flatten())
            .flat_map(|p| p.to_array()),
    );
    let corners: Vec<[[BigInt; 3]; 3]> = triangles
        .iter()
        .map(|t| t.map(|v| fixed.point(mesh.positions[v as usize])))
        .collect();

    for (i, &v) in mesh.positions.iter().enumerate() {
        let vi = fixed.point(v);
        let mut distance_to = Vec::with_capacity(bones);
        let mut visible = Vec::with_capacity(bones);
        for (j, &q) in points[i].iter().enumerate() {
            let d = distance(v, q);
            distance_to.push(d);
            seen.pairs += 1;
            seen.messy_points +=
                usize::from(q.to_array().iter().any(|&x| (x * 1048576.0).fract() != 0.0));
            if d == 0.0 {
                visible.push(true);
                continue;
            }
            let qi = fixed.point(q);
            let (mut interior, mut boundary) = (0, 0);
            for (t, tri) in triangles.iter().enumerate() {
                if tri.contains(&(i as u32)) {
                    continue;
                }
                match exact_contact(&vi, &qi, &corners[t]) {
                    Contact::None => {}
                    Contact::Interior => interior += 1,
                    Contact::Boundary => boundary += 1,
                }
            }
            let blocked = interior + boundary > 0;
            seen.blocked += usize::from(blocked);
            seen.boundary_contacts += boundary;
            seen.blocked_by_boundary_only += usize::from(interior == 0 && boundary > 0);
            assert_eq!(
                tree.blocked(i as u32, v, q),
                blocked,
                "{case}: vertex {} to bone {} (segment {v} → {q}): the tree says blocked = {}, \
                 exact arithmetic {blocked} ({interior} interior, {boundary} edge/corner contacts)",
                i + 1,
                j + 1,
                !blocked
            );
            visible.push(!blocked);
        }
        let ties = |best: f64, d: f64| d - best <= TIE_TOLERANCE * d;
        let best = distance_to.iter().copied().fold(f64::INFINITY, f64::min);
        let s: Vec<u32> = (0..bones as u32)
            .filter(|&j| ties(best, distance_to[j as usize]))
            .collect();
        let best_visible = (0..bones)
            .filter(|&j| visible[j])
            .map(|j| distance_to[j])
            .fold(f64::INFINITY, f64::min);
        let c: Vec<u32> = (0..bones as u32)
            .filter(|&j| visible[j as usize] && ties(best_visible, distance_to[j as usize]))
            .collect();
        let h = if best_visible.is_finite() {
            1.0 / (best_visible * best_visible)
        } else {
            0.0
        };
        assert_eq!(
            rigged.closest.row(i),
            s.as_slice(),
            "{case}: S row {}",
            i + 1
        );
        assert_eq!(
            rigged.visible.row(i),
            c.as_slice(),
            "{case}: C row {}",
            i + 1
        );
        assert_eq!(
            rigged.heat[i].to_bits(),
            h.to_bits(),
            "{case}: h row {}: {} against {h}",
            i + 1,
            rigged.heat[i]
        );
    }
}

#[test]
fn every_vertex_bone_pair_of_grid_meshes_matches_exact_arithmetic() {
    let mut seen = Seen::default();
    for seed in 1..=6u64 {
        let seed = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        // Integers; small dyadics (× 3/8, exact); and far from the origin (+1000.5, exact).
        for (scale, shift) in [(1.0, 0.0), (0.375, 0.0), (1.0, 1000.5)] {
            check_case(seed, scale, shift, &mut seen);
        }
    }
    eprintln!(
        "{} pairs, {} blocked, {} edge/corner contacts, {} pairs blocked by those alone, {} \
         closest points with full fractions",
        seen.pairs,
        seen.blocked,
        seen.boundary_contacts,
        seen.blocked_by_boundary_only,
        seen.messy_points
    );
    assert!(
        seen.blocked > seen.pairs / 10 && seen.blocked < seen.pairs * 9 / 10,
        "{} of {} pairs blocked: expected a mix",
        seen.blocked,
        seen.pairs
    );
    assert!(
        seen.boundary_contacts > 1_000 && seen.blocked_by_boundary_only > 100,
        "only {} edge/corner contacts and {} pairs blocked by them alone: the grid cases \
         should meet edges and corners often",
        seen.boundary_contacts,
        seen.blocked_by_boundary_only
    );
    assert!(
        seen.messy_points > 100,
        "only {} closest points off the grid",
        seen.messy_points
    );
}
