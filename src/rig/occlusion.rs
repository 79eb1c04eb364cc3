//! Visibility queries for the attachment (SPEC §4): does the open segment from a vertex to a
//! point on a bone meet a triangle of the mesh?
//!
//! A bounding volume hierarchy over the triangles (binned surface-area heuristic along the
//! longest axis, f64 boxes, the two halves of large nodes built on both cores) makes a query
//! cost about log F instead of F. We wrote our own rather than take a crate: the
//! hit rule is exact and peculiar (closed triangle, open segment, triangles that contain the
//! query vertex skipped, parallel segments never hit), the queries are segments rather than
//! rays, and everything must be f64 — the ray-tracing crates we looked at are f32 or rays.

use glam::DVec3;
use rayon::prelude::*;

/// Triangles at most per leaf.
const LEAF_SIZE: usize = 4;
/// Bins per axis for the surface-area heuristic.
const BINS: usize = 12;

#[derive(Clone, Copy, Debug)]
struct Aabb {
    min: DVec3,
    max: DVec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    fn grow(&mut self, p: DVec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    fn merge(&mut self, other: &Aabb) {
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    fn half_area(&self) -> f64 {
        let d = (self.max - self.min).max(DVec3::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    }
}

/// A node: `count == 0` is an inner node whose children are `first` and `first + 1`; otherwise
/// a leaf holding triangles `order[first..first + count]`.
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    first: u32,
    count: u32,
}

/// Below this many triangles a subtree is built on one thread: splitting the work further
/// costs more in copying and joining than it saves.
const PARALLEL_BUILD_MIN: usize = 8192;

/// A triangle as the hit test uses it: a corner, the two edges from it and their lengths,
/// computed once here exactly as the test would compute them for every query (so the
/// answers are the same bits as [`segment_hits_triangle`] on the corners).
#[derive(Clone, Copy, Debug)]
struct Triangle {
    origin: DVec3,
    e1: DVec3,
    e2: DVec3,
    e1_length: f64,
    e2_length: f64,
}

impl Triangle {
    fn new(corners: &[DVec3; 3]) -> Triangle {
        let e1 = corners[1] - corners[0];
        let e2 = corners[2] - corners[0];
        Triangle {
            origin: corners[0],
            e1,
            e2,
            e1_length: e1.length(),
            e2_length: e2.length(),
        }
    }
}

/// The triangles of a mesh, arranged for segment queries.
pub struct Occluders {
    /// Each triangle ready for the hit test, in the order of the tree's leaves.
    triangles: Vec<Triangle>,
    /// Corner vertex indices of each triangle, same order (to skip the query vertex's own).
    vertices: Vec<[u32; 3]>,
    nodes: Vec<Node>,
}

impl Occluders {
    pub fn new(positions: &[DVec3], triangles: &[[u32; 3]]) -> Occluders {
        let tri_corners: Vec<[DVec3; 3]> = triangles
            .par_iter()
            .map(|t| t.map(|v| positions[v as usize]))
            .collect();
        let centroids: Vec<DVec3> = tri_corners
            .par_iter()
            .map(|c| (c[0] + c[1] + c[2]) / 3.0)
            .collect();
        let boxes: Vec<Aabb> = tri_corners
            .par_iter()
            .map(|c| {
                let mut b = Aabb::EMPTY;
                for p in c {
                    b.grow(*p);
                }
                b
            })
            .collect();
        let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
        let mut root_box = Aabb::EMPTY;
        for b in &boxes {
            root_box.merge(b);
        }
        let mut nodes = build_subtree(&mut order, 0, root_box, &centroids, &boxes);
        // Pad every box outwards by a little more than rounding, so the box test can only
        // err on the side of testing a triangle; the triangle test alone decides a hit.
        let scale = root_box
            .max
            .abs()
            .max(root_box.min.abs())
            .max_element()
            .max(1.0);
        let pad = DVec3::splat(scale * 1e-12);
        for node in &mut nodes {
            node.bounds.min -= pad;
            node.bounds.max += pad;
        }
        Occluders {
            triangles: order
                .par_iter()
                .map(|&t| Triangle::new(&tri_corners[t as usize]))
                .collect(),
            vertices: order.iter().map(|&t| triangles[t as usize]).collect(),
            nodes,
        }
    }

    /// True when the open segment from `from` (the position of vertex `vertex`) to `to` meets
    /// a triangle that does not contain `vertex`, under the hit rule of §4.
    pub fn blocked(&self, vertex: u32, from: DVec3, to: DVec3) -> bool {
        if self.triangles.is_empty() {
            return false;
        }
        let dir = to - from;
        let dir_length = dir.length();
        let inv_dir = dir.recip();
        if segment_enters_box(from, inv_dir, &self.nodes[0].bounds).is_none() {
            return false;
        }
        // Children are tested before they are pushed, the nearer one pushed last so that it
        // is searched first: a blocked segment usually meets its occluder early.
        let mut stack = [0u32; 64];
        let mut top = 1;
        stack[0] = 0;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if node.count == 0 {
                if top + 2 > stack.len() {
                    // Deeper than any tree SAH builds for 2^32 triangles; test by brute force
                    // rather than lose a hit.
                    return self.blocked_brute_force(vertex, from, to);
                }
                let (left, right) = (node.first, node.first + 1);
                match segment_enters_boxes(
                    from,
                    inv_dir,
                    &self.nodes[left as usize].bounds,
                    &self.nodes[right as usize].bounds,
                ) {
                    (Some(l), Some(r)) => {
                        let (near, far) = if l <= r { (left, right) } else { (right, left) };
                        stack[top] = far;
                        stack[top + 1] = near;
                        top += 2;
                    }
                    (Some(_), None) => {
                        stack[top] = left;
                        top += 1;
                    }
                    (None, Some(_)) => {
                        stack[top] = right;
                        top += 1;
                    }
                    (None, None) => {}
                }
            } else {
                let range = node.first as usize..(node.first + node.count) as usize;
                for t in range {
                    if self.vertices[t].contains(&vertex) {
                        continue;
                    }
                    if hits(from, dir, dir_length, &self.triangles[t]) {
                        return true;
                    }
                }
            }
        }
        false
    }

    fn blocked_brute_force(&self, vertex: u32, from: DVec3, to: DVec3) -> bool {
        let dir = to - from;
        let dir_length = dir.length();
        self.triangles
            .iter()
            .zip(&self.vertices)
            .any(|(t, v)| !v.contains(&vertex) && hits(from, dir, dir_length, t))
    }
}

/// The tree over `order` (triangles `offset..offset + order.len()` of the final order),
/// rearranging `order`; node 0 is the root, children of an inner node are adjacent, and node
/// indices are local to the returned list. Large subtrees build their halves on both cores.
fn build_subtree(
    order: &mut [u32],
    offset: usize,
    bounds: Aabb,
    centroids: &[DVec3],
    boxes: &[Aabb],
) -> Vec<Node> {
    if order.len() < PARALLEL_BUILD_MIN {
        return build_sequential(order, offset, bounds, centroids, boxes);
    }
    let Some((mid, left_box, right_box)) = split(order, &bounds, centroids, boxes) else {
        return vec![Node {
            bounds,
            first: offset as u32,
            count: order.len() as u32,
        }];
    };
    let (left_order, right_order) = order.split_at_mut(mid);
    let (left, right) = rayon::join(
        || build_subtree(left_order, offset, left_box, centroids, boxes),
        || build_subtree(right_order, offset + mid, right_box, centroids, boxes),
    );
    // Root, the two child roots side by side, then the rest of each child's nodes.
    let (left_count, right_count) = (left.len(), right.len());
    let left_index = |k: u32| if k == 0 { 1 } else { k + 2 };
    let right_index = |k: u32| {
        if k == 0 {
            2
        } else {
            k + left_count as u32 + 1
        }
    };
    let remap = |node: &Node, index: &dyn Fn(u32) -> u32| {
        let mut node = *node;
        if node.count == 0 {
            node.first = index(node.first);
        }
        node
    };
    let mut nodes = Vec::with_capacity(1 + left_count + right_count);
    nodes.push(Node {
        bounds,
        first: 1,
        count: 0,
    });
    nodes.push(remap(&left[0], &left_index));
    nodes.push(remap(&right[0], &right_index));
    nodes.extend(left[1..].iter().map(|n| remap(n, &left_index)));
    nodes.extend(right[1..].iter().map(|n| remap(n, &right_index)));
    nodes
}

/// [`build_subtree`] on one thread: nodes split with an explicit stack, children allocated in
/// pairs.
fn build_sequential(
    order: &mut [u32],
    offset: usize,
    bounds: Aabb,
    centroids: &[DVec3],
    boxes: &[Aabb],
) -> Vec<Node> {
    let mut nodes = Vec::with_capacity(2 * order.len() / LEAF_SIZE + 1);
    nodes.push(Node {
        bounds,
        first: 0,
        count: order.len() as u32,
    });
    let mut stack = vec![0usize];
    while let Some(n) = stack.pop() {
        let Node {
            bounds,
            first,
            count,
        } = nodes[n];
        if (count as usize) <= LEAF_SIZE {
            continue;
        }
        let range = first as usize..(first + count) as usize;
        let Some((mid, left_box, right_box)) =
            split(&mut order[range.clone()], &bounds, centroids, boxes)
        else {
            continue;
        };
        let left = range.start..range.start + mid;
        let right = range.start + mid..range.end;
        let child = nodes.len();
        for (part, b) in [(left, left_box), (right, right_box)] {
            nodes.push(Node {
                bounds: b,
                first: part.start as u32,
                count: part.len() as u32,
            });
        }
        nodes[n].first = child as u32;
        nodes[n].count = 0;
        stack.push(child);
        stack.push(child + 1);
    }
    // Leaves name their triangles by place in the whole order.
    for node in &mut nodes {
        if node.count > 0 {
            node.first += offset as u32;
        }
    }
    nodes
}

/// Binned SAH split of `order` (whose triangles' boxes make `bounds`) in place; returns the
/// size of the left part and the boxes of the two parts, or None when keeping a leaf is
/// cheaper (or all centroids coincide). The parts are the bins on either side of the best
/// plane, so their boxes are the unions of their bins' boxes, exact (min and max round
/// nothing): no further pass over the triangles for them, nor for `bounds`.
fn split(
    order: &mut [u32],
    bounds: &Aabb,
    centroids: &[DVec3],
    boxes: &[Aabb],
) -> Option<(usize, Aabb, Aabb)> {
    let mut centre_box = Aabb::EMPTY;
    for &t in order.iter() {
        centre_box.grow(centroids[t as usize]);
    }
    let extent = centre_box.max - centre_box.min;
    // Only the longest axis of the centroids is binned: a third of the build's work, and on
    // a body mesh the trees answer queries as fast (benches/rig.rs). The tree's shape never
    // changes an answer, only how many boxes a query opens.
    let axis = extent.max_position();
    if extent[axis] <= 0.0 {
        return None;
    }
    let mut bin_boxes = [Aabb::EMPTY; BINS];
    let mut bin_counts = [0usize; BINS];
    let scale = BINS as f64 / extent[axis];
    let bin_of = |t: u32| -> usize {
        let k = ((centroids[t as usize][axis] - centre_box.min[axis]) * scale) as usize;
        k.min(BINS - 1)
    };
    for &t in order.iter() {
        let k = bin_of(t);
        bin_counts[k] += 1;
        bin_boxes[k].merge(&boxes[t as usize]);
    }
    // Sweep from the right to know each suffix's box and count.
    let mut right_box = [Aabb::EMPTY; BINS];
    let mut right_count = [0usize; BINS];
    let mut acc = Aabb::EMPTY;
    let mut n = 0;
    for k in (1..BINS).rev() {
        acc.merge(&bin_boxes[k]);
        n += bin_counts[k];
        right_box[k] = acc;
        right_count[k] = n;
    }
    // (cost, last bin on the left, left box)
    let mut best: Option<(f64, usize, Aabb)> = None;
    let mut acc = Aabb::EMPTY;
    let mut n = 0;
    for k in 0..BINS - 1 {
        acc.merge(&bin_boxes[k]);
        n += bin_counts[k];
        if n == 0 || right_count[k + 1] == 0 {
            continue;
        }
        let cost =
            acc.half_area() * n as f64 + right_box[k + 1].half_area() * right_count[k + 1] as f64;
        if best.is_none_or(|(c, _, _)| cost < c) {
            best = Some((cost, k, acc));
        }
    }
    let (cost, last_left, left_box) = best?;
    // A leaf costs (its triangles) × area; splitting costs a traversal step plus the children.
    if order.len() <= 2 * LEAF_SIZE && cost >= bounds.half_area() * order.len() as f64 {
        return None;
    }
    // By bin, so that each part is exactly the triangles whose boxes made its box; neither
    // part is empty (the sweep skipped empty sides).
    let mut left = 0;
    for i in 0..order.len() {
        if bin_of(order[i]) <= last_left {
            order.swap(i, left);
            left += 1;
        }
    }
    Some((left, left_box, right_box[last_left + 1]))
}

/// Slab test of the closed segment `from + λ·dir`, λ ∈ [0, 1], against a box: the λ at
/// which it enters, or None when it misses. Branch-free min/max; a NaN from 0·∞ (segment
/// parallel to a slab and on its face) is ignored by min/max, which can only let more boxes
/// through — the triangle test alone decides a hit.
fn segment_enters_box(from: DVec3, inv_dir: DVec3, b: &Aabb) -> Option<f64> {
    let t0 = (b.min - from) * inv_dir;
    let t1 = (b.max - from) * inv_dir;
    let near = t0.min(t1);
    let far = t0.max(t1);
    let enter = near.x.max(near.y).max(near.z).max(0.0);
    let leave = far.x.min(far.y).min(far.z).min(1.0);
    (enter <= leave).then_some(enter)
}

/// [`segment_enters_box`] for two boxes at once, the same answers bit for bit: on x86-64 the
/// two boxes go in the two lanes of SSE2 registers (half the instructions of two calls, and
/// the box tests are most of a query). The scalar test takes each axis's near and far with
/// glam's `DVec3::min`/`max` (a comparison and a select: `minpd`/`maxpd` exactly) and then
/// folds them with `f64::max`/`min`, whose rule for NaN (the other operand is returned) is
/// rebuilt here around `maxpd`/`minpd` (which return the second operand when either is NaN).
/// A test compares it with two calls on segments lying on box faces and with zero direction
/// components, where the NaNs arise.
#[inline(always)]
fn segment_enters_boxes(
    from: DVec3,
    inv_dir: DVec3,
    a: &Aabb,
    b: &Aabb,
) -> (Option<f64>, Option<f64>) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        // SAFETY: SSE2 is part of the x86-64 baseline, so these intrinsics are always
        // available; they only compute on values (loads and stores go through arrays here).
        unsafe {
            // f64::min / f64::max: minpd(x, y) is y when either is NaN; where y is NaN take x.
            let min = |x: __m128d, y: __m128d| {
                let y_nan = _mm_cmpunord_pd(y, y);
                _mm_or_pd(_mm_and_pd(y_nan, x), _mm_andnot_pd(y_nan, _mm_min_pd(x, y)))
            };
            let max = |x: __m128d, y: __m128d| {
                let y_nan = _mm_cmpunord_pd(y, y);
                _mm_or_pd(_mm_and_pd(y_nan, x), _mm_andnot_pd(y_nan, _mm_max_pd(x, y)))
            };
            let axis = |low: f64, high: f64, lo_b: f64, hi_b: f64, from: f64, inv: f64| {
                // Lane 0 box a, lane 1 box b: (bound − from) · inv, as the scalar test.
                let (f, i) = (_mm_set1_pd(from), _mm_set1_pd(inv));
                let t0 = _mm_mul_pd(_mm_sub_pd(_mm_set_pd(lo_b, low), f), i);
                let t1 = _mm_mul_pd(_mm_sub_pd(_mm_set_pd(hi_b, high), f), i);
                // glam's DVec3::min/max are `if x < y { x } else { y }` (and `>`): minpd and
                // maxpd exactly.
                (_mm_min_pd(t0, t1), _mm_max_pd(t0, t1))
            };
            let (near_x, far_x) = axis(a.min.x, a.max.x, b.min.x, b.max.x, from.x, inv_dir.x);
            let (near_y, far_y) = axis(a.min.y, a.max.y, b.min.y, b.max.y, from.y, inv_dir.y);
            let (near_z, far_z) = axis(a.min.z, a.max.z, b.min.z, b.max.z, from.z, inv_dir.z);
            // The same nesting as near.x.max(near.y).max(near.z).max(0.0), and for far:
            // those are f64's max and min.
            let enter = max(max(max(near_x, near_y), near_z), _mm_set1_pd(0.0));
            let leave = min(min(min(far_x, far_y), far_z), _mm_set1_pd(1.0));
            let inside = _mm_movemask_pd(_mm_cmple_pd(enter, leave));
            let mut entered = [0.0f64; 2];
            _mm_storeu_pd(entered.as_mut_ptr(), enter);
            (
                (inside & 1 != 0).then_some(entered[0]),
                (inside & 2 != 0).then_some(entered[1]),
            )
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        (
            segment_enters_box(from, inv_dir, a),
            segment_enters_box(from, inv_dir, b),
        )
    }
}

/// The hit rule of §4 for the segment `from + λ·dir`: β ≥ 0, γ ≥ 0, β + γ ≤ 1, 0 < λ < 1
/// (triangle closed, segment open); a segment parallel to the triangle's plane never hits.
/// Möller–Trumbore, in f64.
pub fn segment_hits_triangle(from: DVec3, dir: DVec3, corners: &[DVec3; 3]) -> bool {
    hits(from, dir, dir.length(), &Triangle::new(corners))
}

/// [`segment_hits_triangle`] with the segment's length and the triangle's edges given.
/// Always inlined: it is the inner loop of every leaf, and a call per triangle showed up in
/// profiles.
#[inline(always)]
fn hits(from: DVec3, dir: DVec3, dir_length: f64, triangle: &Triangle) -> bool {
    let Triangle {
        origin,
        e1,
        e2,
        e1_length,
        e2_length,
    } = *triangle;
    let p = dir.cross(e2);
    let det = e1.dot(p);
    // Parallel: det is the triple product dir · (e2 × e1); compare it with the product of the
    // lengths so the test does not depend on the mesh's units. A degenerate (zero-area)
    // triangle has det = 0 as well and hits nothing.
    let scale = dir_length * e1_length * e2_length;
    if det.abs() <= scale * 1e-12 || scale == 0.0 {
        return false;
    }
    let inv = 1.0 / det;
    let s = from - origin;
    let beta = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&beta) {
        return false;
    }
    let q = s.cross(e1);
    let gamma = dir.dot(q) * inv;
    if gamma < 0.0 || beta + gamma > 1.0 {
        return false;
    }
    let lambda = e2.dot(q) * inv;
    lambda > 0.0 && lambda < 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point of the coarse grid {−1, −0.5, ±0, 0.5, 1}³, zeros of both signs, from a
    /// fixed xorshift sequence.
    fn grid_point(state: &mut u64) -> DVec3 {
        let mut coordinate = || {
            *state ^= *state << 13;
            *state ^= *state >> 7;
            *state ^= *state << 17;
            match *state % 6 {
                5 => -0.0,
                k => (k as f64 - 2.0) * 0.5,
            }
        };
        DVec3::new(coordinate(), coordinate(), coordinate())
    }

    #[test]
    fn two_boxes_at_once_answer_as_one_at_a_time() {
        // Boxes and segments on a coarse grid, so that segments often start exactly on a box
        // face and often have zero direction components (±∞ in inv_dir, NaN from 0·∞): the
        // cases where min and max meet NaN.
        let mut state = 0x1234_5678_9ABC_DEF1u64;
        let mut unbounded = 0;
        for _ in 0..200_000 {
            let (p, q) = (grid_point(&mut state), grid_point(&mut state));
            let (r, t) = (grid_point(&mut state), grid_point(&mut state));
            let (from, to) = (grid_point(&mut state), grid_point(&mut state));
            let a = Aabb {
                min: p.min(q),
                max: p.max(q),
            };
            let b = Aabb {
                min: r.min(t),
                max: r.max(t),
            };
            let inv_dir = (to - from).recip();
            let one_by_one = (
                segment_enters_box(from, inv_dir, &a),
                segment_enters_box(from, inv_dir, &b),
            );
            let both = segment_enters_boxes(from, inv_dir, &a, &b);
            // Equal as numbers (a −0 for a +0 orders children the same way).
            assert_eq!(
                both, one_by_one,
                "from {from} to {to}, boxes {a:?} and {b:?}: two at once {both:?}, one at a time {one_by_one:?}"
            );
            unbounded += usize::from(!inv_dir.is_finite());
        }
        assert!(
            unbounded > 10_000,
            "only {unbounded} segments had a zero direction component"
        );
    }

    /// The triangle (0,0,0), (1,0,0), (0,1,0) in the plane z = 0.
    fn unit_triangle() -> [DVec3; 3] {
        [DVec3::ZERO, DVec3::X, DVec3::Y]
    }

    fn hits(from: DVec3, to: DVec3) -> bool {
        segment_hits_triangle(from, to - from, &unit_triangle())
    }

    #[test]
    fn segment_through_interior_hits() {
        assert!(hits(
            DVec3::new(0.25, 0.25, 1.0),
            DVec3::new(0.25, 0.25, -1.0)
        ));
    }

    #[test]
    fn segment_through_edge_hits_because_the_triangle_is_closed() {
        // Through the edge x + y = 1 and through the edge y = 0.
        assert!(hits(DVec3::new(0.5, 0.5, 1.0), DVec3::new(0.5, 0.5, -1.0)));
        assert!(hits(DVec3::new(0.5, 0.0, 1.0), DVec3::new(0.5, 0.0, -1.0)));
    }

    #[test]
    fn segment_through_corner_hits() {
        assert!(hits(DVec3::new(0.0, 0.0, 1.0), DVec3::new(0.0, 0.0, -1.0)));
        assert!(hits(DVec3::new(1.0, 0.0, 1.0), DVec3::new(1.0, 0.0, -1.0)));
    }

    #[test]
    fn segment_ending_exactly_on_the_triangle_does_not_hit() {
        // λ = 1 at the plane: the segment is open.
        assert!(!hits(
            DVec3::new(0.25, 0.25, 1.0),
            DVec3::new(0.25, 0.25, 0.0)
        ));
        // And λ = 0 (starting on it) does not hit either.
        assert!(!hits(
            DVec3::new(0.25, 0.25, 0.0),
            DVec3::new(0.25, 0.25, 1.0)
        ));
    }

    #[test]
    fn segment_parallel_to_the_triangle_does_not_hit() {
        // In the plane itself, across the triangle, and above it.
        assert!(!hits(
            DVec3::new(-1.0, 0.25, 0.0),
            DVec3::new(2.0, 0.25, 0.0)
        ));
        assert!(!hits(
            DVec3::new(-1.0, 0.25, 0.5),
            DVec3::new(2.0, 0.25, 0.5)
        ));
    }

    #[test]
    fn segment_outside_misses() {
        assert!(!hits(DVec3::new(0.6, 0.6, 1.0), DVec3::new(0.6, 0.6, -1.0)));
        assert!(!hits(
            DVec3::new(-0.01, 0.5, 1.0),
            DVec3::new(-0.01, 0.5, -1.0)
        ));
    }

    #[test]
    fn segment_from_a_corner_of_the_triangle_itself_does_not_hit() {
        // Vertex 0 is a corner of the only triangle: that triangle is never its occluder.
        let positions = unit_triangle().to_vec();
        let occluders = Occluders::new(&positions, &[[0, 1, 2]]);
        assert!(!occluders.blocked(0, positions[0], DVec3::new(0.3, 0.3, -1.0)));
        // The same segment from a vertex that is not a corner is judged by the rule (λ = 0:
        // no hit), and a segment from elsewhere through the triangle is blocked.
        assert!(!occluders.blocked(7, positions[0], DVec3::new(0.3, 0.3, -1.0)));
        assert!(occluders.blocked(7, DVec3::new(0.25, 0.25, 1.0), DVec3::new(0.25, 0.25, -1.0)));
        // That same crossing segment is not blocked for vertex 0: only the exclusion of the
        // triangles that contain the query vertex tells the two apart.
        assert!(!occluders.blocked(0, DVec3::new(0.25, 0.25, 1.0), DVec3::new(0.25, 0.25, -1.0)));
    }

    #[test]
    fn tree_agrees_with_brute_force_on_a_grid_of_triangles() {
        // A wavy sheet of 2·20·20 triangles and segments crossing it in many directions.
        tree_agrees_with_brute_force_on_a_sheet(21);
    }

    #[test]
    fn tree_built_on_both_cores_agrees_with_brute_force() {
        // 2·90·90 = 16 200 triangles: the top of the tree is built by the parallel path.
        const { assert!(2 * 90 * 90 > PARALLEL_BUILD_MIN) };
        tree_agrees_with_brute_force_on_a_sheet(91);
    }

    /// A wavy n×n sheet over [0, (n−1)/10]² and segments crossing it in many directions.
    fn tree_agrees_with_brute_force_on_a_sheet(n: usize) {
        let spacing = 2.0 / (n - 1) as f64;
        let mut positions = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let (x, y) = (i as f64 * spacing, j as f64 * spacing);
                positions.push(DVec3::new(x, y, 0.1 * (3.0 * x).sin() * (2.0 * y).cos()));
            }
        }
        let mut triangles = Vec::new();
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let a = (j * n + i) as u32;
                triangles.push([a, a + 1, a + n as u32]);
                triangles.push([a + 1, a + n as u32 + 1, a + n as u32]);
            }
        }
        let occluders = Occluders::new(&positions, &triangles);
        let mut hits_seen = 0;
        for k in 0..2000 {
            let t = k as f64;
            // Odd k: the segment starts at a vertex of the sheet, so the tree's skipping of
            // that vertex's own triangles is compared with brute force's too.
            let vertex = if k % 2 == 1 {
                ((k * 7919) % (n * n)) as u32
            } else {
                u32::MAX
            };
            let from = if vertex == u32::MAX {
                DVec3::new(
                    (t * 0.37).sin() + 1.0,
                    (t * 0.11).cos() + 1.0,
                    0.5 * (t * 0.7).sin(),
                )
            } else {
                positions[vertex as usize]
            };
            let to = DVec3::new(
                (t * 0.23).cos() + 1.0,
                (t * 0.53).sin() + 1.0,
                -0.5 * (t * 0.3).cos(),
            );
            let fast = occluders.blocked(vertex, from, to);
            let slow = occluders.blocked_brute_force(vertex, from, to);
            assert_eq!(
                fast, slow,
                "tree and brute force disagree for segment {from} → {to} from vertex {vertex}"
            );
            hits_seen += fast as usize;
        }
        assert!(
            hits_seen > 100,
            "the test segments should hit the sheet often, hit {hits_seen}"
        );
    }
}
