//! Visibility queries for the attachment (spec §4): does the open segment from a vertex to its
//! closest point on a bone meet a triangle of the mesh? Decided exactly, as if in rational
//! arithmetic, on the f64 values of the points (docs/exact-visibility.md).
//!
//! A bounding volume hierarchy over the triangles (a linear BVH: the triangles sorted along
//! the Morton curve of their centroids, ranges split where their codes first differ, f64
//! boxes) makes a query cost about log F instead of F. We wrote our own rather than take a crate: the
//! hit rule is exact and peculiar (closed triangle, open segment, triangles that contain the
//! query vertex skipped, parallel segments never hit), the queries are segments rather than
//! rays, and everything must be f64 — general ray-tracing crates trace f32 rays.
//!
//! Exact, in three parts:
//! - Each triangle test is a floating-point filter ([`filter`]) that computes the five
//!   determinants of the hit rule with a proven bound on their error and settles nearly every
//!   test; where a sign is too close to call, the exact predicates of [`super::exact`] decide.
//! - The box tests are conservative: the slab test's comparison is widened by a proven bound
//!   on its rounding ([`WIDEN`]), so a box the exact segment meets is never culled.
//! - Both proofs assume plain coordinates (0 or magnitudes in [2^-200, 2^300], see
//!   [`super::exact`]): a triangle with another corner goes straight to the exact predicates,
//!   and boxes are rounded outward to plain values; a query whose own ends are not plain tests
//!   every triangle with the exact predicates.

use glam::DVec3;
use rayon::prelude::*;

use super::exact::{self, is_plain, is_plain_point, PLAIN_MAX, PLAIN_MIN};

/// Triangles at most per leaf.
const LEAF_SIZE: usize = 4;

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
}

/// A node: `count == 0` is an inner node whose children are `first` and `first + 1`; otherwise
/// a leaf holding triangles `order[first..first + count]`.
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    first: u32,
    count: u32,
}

/// A triangle abc as the filter uses it: the corner a, the rounded edges fl(b − a) and
/// fl(c − a), and the largest magnitude of each edge's components (for the error bounds),
/// made once here.
#[derive(Clone, Copy, Debug)]
struct Triangle {
    origin: DVec3,
    e1: DVec3,
    e2: DVec3,
    /// max |e1_k|; +∞ when a corner has a coordinate that is not plain: the filter's bounds are
    /// then ∞ or NaN, it decides nothing, and every test of the triangle is exact.
    e1_norm: f64,
    e2_norm: f64,
}

impl Triangle {
    fn new(corners: &[DVec3; 3]) -> Triangle {
        let e1 = corners[1] - corners[0];
        let e2 = corners[2] - corners[0];
        let plain = corners.iter().all(|&c| is_plain_point(c));
        let norm = |e: DVec3| if plain { max_abs(e) } else { f64::INFINITY };
        Triangle {
            origin: corners[0],
            e1,
            e2,
            e1_norm: norm(e1),
            e2_norm: norm(e2),
        }
    }
}

/// How triangle tests were decided: counted for benchmarks and tests
/// ([`Occluders::blocked_counted`]); the rig's queries count nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TestCounts {
    /// Triangle tests made (their boxes passed; the query vertex's own triangles skipped).
    pub tests: u64,
    /// Of those, the ones the filter could not settle, decided by the exact predicates.
    pub exact: u64,
}

/// What a query counts: nothing (`()`, which compiles away) or [`TestCounts`].
trait Tally {
    fn test(&mut self);
    fn exact(&mut self);
}

impl Tally for () {
    #[inline(always)]
    fn test(&mut self) {}
    #[inline(always)]
    fn exact(&mut self) {}
}

impl Tally for TestCounts {
    fn test(&mut self) {
        self.tests += 1;
    }
    fn exact(&mut self) {
        self.exact += 1;
    }
}

/// A segment query: its ends, and what every triangle and box test of it shares.
struct Query {
    from: DVec3,
    to: DVec3,
    /// fl(to − from).
    dir: DVec3,
    inv_dir: DVec3,
    /// K · max |dir_k|: the part of the filter's error bounds that [`filter`] would otherwise
    /// multiply out for every triangle.
    k_dir: f64,
}

impl Query {
    fn new(from: DVec3, to: DVec3) -> Query {
        let dir = to - from;
        Query {
            from,
            to,
            dir,
            inv_dir: dir.recip(),
            k_dir: K * max_abs(dir),
        }
    }
}

/// The triangles of a mesh, arranged for segment queries.
pub struct Occluders {
    /// Each triangle ready for the filter, in the order of the tree's leaves.
    triangles: Vec<Triangle>,
    /// Corner vertex indices of each triangle, same order (to skip the query vertex's own, and
    /// for the exact predicates, which take the corners themselves).
    vertices: Vec<[u32; 3]>,
    nodes: Vec<Node>,
    positions: Vec<DVec3>,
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
        let (order, mut nodes) = build_tree(&centroids, &tri_corners);
        // The boxes are the exact extremes of their corners (min and max round nothing). The
        // box test's proof wants plain bounds: round any other outward to a plain value or ∞
        // (a no-op on a mesh whose coordinates are all plain).
        for node in &mut nodes {
            node.bounds.min = node.bounds.min.map(plain_at_most);
            node.bounds.max = node.bounds.max.map(|x| -plain_at_most(-x));
        }
        Occluders {
            triangles: order
                .par_iter()
                .map(|&t| Triangle::new(&tri_corners[t as usize]))
                .collect(),
            vertices: order.iter().map(|&t| triangles[t as usize]).collect(),
            nodes,
            positions: positions.to_vec(),
        }
    }

    /// True when the open segment from `from` (the position of vertex `vertex`) to `to` meets
    /// a triangle that does not contain `vertex`, under the hit rule of §4, decided exactly.
    pub fn blocked(&self, vertex: u32, from: DVec3, to: DVec3) -> bool {
        self.blocked_tallied(vertex, from, to, &mut ())
    }

    /// [`Occluders::blocked`], adding to `counts` how its triangle tests were decided.
    pub fn blocked_counted(
        &self,
        vertex: u32,
        from: DVec3,
        to: DVec3,
        counts: &mut TestCounts,
    ) -> bool {
        self.blocked_tallied(vertex, from, to, counts)
    }

    fn blocked_tallied<T: Tally>(
        &self,
        vertex: u32,
        from: DVec3,
        to: DVec3,
        tally: &mut T,
    ) -> bool {
        if self.triangles.is_empty() {
            return false;
        }
        if !(is_plain_point(from) && is_plain_point(to)) {
            // Neither the box tests' proof nor the filter's holds: every triangle, exactly.
            return (0..self.triangles.len()).any(|t| {
                !self.vertices[t].contains(&vertex) && {
                    tally.test();
                    tally.exact();
                    exact::segment_hits_triangle(from, to, &self.corners(t))
                }
            });
        }
        let query = Query::new(from, to);
        if segment_enters_box(from, query.inv_dir, &self.nodes[0].bounds).is_none() {
            return false;
        }
        // A segment that moves along every axis meets no NaN in the box tests (see
        // [`segment_enters_boxes`]); one that does not (a vertex and a bone point on a symmetry
        // plane) takes the variant that handles faces.
        if query.dir.cmpeq(DVec3::ZERO).any() {
            self.traverse::<true, T>(vertex, &query, tally)
        } else {
            self.traverse::<false, T>(vertex, &query, tally)
        }
    }

    /// The search of the tree for a segment whose root box test passed; `FACES`: whether a
    /// component of its direction is zero.
    #[inline(always)]
    fn traverse<const FACES: bool, T: Tally>(
        &self,
        vertex: u32,
        query: &Query,
        tally: &mut T,
    ) -> bool {
        // Children are tested before they are pushed, the nearer one pushed last so that it
        // is searched first: a blocked segment usually meets its occluder early.
        // The tree is at most 63 + 32 levels deep (a split per bit of the Morton codes, then
        // halvings of a range of equal codes), and the search holds at most one node a level
        // beside the one it is in.
        let mut stack = [0u32; 128];
        let mut top = 1;
        stack[0] = 0;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if node.count == 0 {
                debug_assert!(top + 2 <= stack.len(), "deeper than the tree can be");
                let (left, right) = (node.first, node.first + 1);
                match segment_enters_boxes::<FACES>(
                    query.from,
                    query.inv_dir,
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
                    if self.hits(t, query, tally) {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// The hit rule for triangle `t` (in leaf order): the filter, and the exact predicates
    /// where it cannot decide.
    #[inline(always)]
    fn hits<T: Tally>(&self, t: usize, query: &Query, tally: &mut T) -> bool {
        tally.test();
        match filter(query, &self.triangles[t]) {
            Verdict::Hit => true,
            Verdict::Miss => false,
            Verdict::Unsure => {
                tally.exact();
                exact::segment_hits_triangle(query.from, query.to, &self.corners(t))
            }
        }
    }

    /// The corners of triangle `t` (in leaf order).
    fn corners(&self, t: usize) -> [DVec3; 3] {
        self.vertices[t].map(|v| self.positions[v as usize])
    }

    /// Every triangle tested, no boxes (plain queries only): what the tests compare the tree
    /// with.
    #[cfg(test)]
    fn blocked_brute_force<T: Tally>(&self, vertex: u32, query: &Query, tally: &mut T) -> bool {
        (0..self.triangles.len())
            .any(|t| !self.vertices[t].contains(&vertex) && self.hits(t, query, tally))
    }
}

/// The largest value ≤ `x` that is plain (see [`super::exact`]), or −∞.
fn plain_at_most(x: f64) -> f64 {
    if is_plain(x) {
        x
    } else if x > PLAIN_MAX {
        PLAIN_MAX
    } else if x < -PLAIN_MAX {
        f64::NEG_INFINITY
    } else if x > 0.0 {
        0.0
    } else {
        -PLAIN_MIN
    }
}

/// max |v_k| (exact: no rounding).
#[inline(always)]
fn max_abs(v: DVec3) -> f64 {
    v.x.abs().max(v.y.abs()).max(v.z.abs())
}

/// Spreads the low 21 bits of `x` out to every third bit (bit k to bit 3k).
fn spread_bits(x: u64) -> u64 {
    let mut x = x & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// The tree over the triangles whose centroids and corners are given: the order of the
/// triangles in the leaves, and the nodes (node 0 the root, the children of an inner node
/// adjacent). A linear BVH: each triangle gets the 63-bit Morton code of its centroid
/// (21 bits an axis in the box of all centroids), they are sorted by code (ties by number,
/// so the tree is the same on every run), and a range of more than [`LEAF_SIZE`] is split
/// where the highest bit in which its first and last codes differ turns to 1 (at its middle
/// when all its codes are equal). Every box is the union of its triangles' corner boxes,
/// exact (min and max round nothing).
///
/// It replaced a binned surface-area-heuristic build (12 bins along the longest axis, the
/// halves of large nodes on both cores): its passes over every triangle at every level cost
/// more than all the queries of a rig (at 137 234 vertices 875 M instructions against 588 M),
/// and on the body meshes the sorted tree answers the queries for 14 % more (673 M) while it
/// builds in 268 M (BENCHMARKS.md, "Speed against Blender"). The tree's shape never changes
/// an answer, only how many boxes a query opens.
/// No triangles: no nodes (a query returns before it looks at the tree).
fn build_tree(centroids: &[DVec3], corners: &[[DVec3; 3]]) -> (Vec<u32>, Vec<Node>) {
    if centroids.is_empty() {
        return (Vec::new(), Vec::new());
    }
    let (order, codes) = morton_order(centroids);
    let mut nodes = split_ranges(&codes);
    fit_boxes(&mut nodes, &order, corners);
    (order, nodes)
}

/// The triangles sorted by the Morton code of their centroid (ties by number), and the codes
/// in that order.
fn morton_order(centroids: &[DVec3]) -> (Vec<u32>, Vec<u64>) {
    let mut centres = Aabb::EMPTY;
    for &c in centroids {
        centres.grow(c);
    }
    const CELLS: f64 = ((1u64 << 21) - 1) as f64;
    let extent = centres.max - centres.min;
    let scale = extent.map(|e| if e > 0.0 { CELLS / e } else { 0.0 });
    let mut keyed: Vec<(u64, u32)> = centroids
        .par_iter()
        .enumerate()
        .map(|(t, &c)| {
            let cell = ((c - centres.min) * scale).clamp(DVec3::ZERO, DVec3::splat(CELLS));
            let code = spread_bits(cell.x as u64) << 2
                | spread_bits(cell.y as u64) << 1
                | spread_bits(cell.z as u64);
            (code, t as u32)
        })
        .collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(code, t)| (t, code)).unzip()
}

/// The nodes over the sorted `codes`, top down (a node's children come after it, adjacent),
/// their boxes still empty: a range of more than [`LEAF_SIZE`] split where its highest
/// differing bit turns to 1, or at its middle when all its codes are equal.
fn split_ranges(codes: &[u64]) -> Vec<Node> {
    let n = codes.len();
    let mut nodes = Vec::with_capacity(2 * n / LEAF_SIZE + 1);
    nodes.push(Node {
        bounds: Aabb::EMPTY,
        first: 0,
        count: n as u32,
    });
    let mut stack = vec![0usize];
    while let Some(k) = stack.pop() {
        let Node { first, count, .. } = nodes[k];
        if count as usize <= LEAF_SIZE {
            continue;
        }
        let (low, high) = (first as usize, (first + count) as usize);
        let mid = if codes[low] == codes[high - 1] {
            low + (high - low) / 2
        } else {
            // Every code of the range shares the bits above `bit`: those with it 0 come first.
            let bit = 63 - (codes[low] ^ codes[high - 1]).leading_zeros();
            low + codes[low..high].partition_point(|&c| (c >> bit) & 1 == 0)
        };
        let child = nodes.len();
        for (first, end) in [(low, mid), (mid, high)] {
            nodes.push(Node {
                bounds: Aabb::EMPTY,
                first: first as u32,
                count: (end - first) as u32,
            });
        }
        nodes[k].first = child as u32;
        nodes[k].count = 0;
        stack.push(child);
        stack.push(child + 1);
    }
    nodes
}

/// Every node's box: a leaf's from its triangles' corners (on all cores), an inner node's the
/// union of its children's, bottom up.
fn fit_boxes(nodes: &mut [Node], order: &[u32], corners: &[[DVec3; 3]]) {
    let leaf_boxes: Vec<Aabb> = nodes
        .par_iter()
        .map(|node| {
            let mut b = Aabb::EMPTY;
            if node.count > 0 {
                for &t in &order[node.first as usize..(node.first + node.count) as usize] {
                    for &p in &corners[t as usize] {
                        b.grow(p);
                    }
                }
            }
            b
        })
        .collect();
    for k in (0..nodes.len()).rev() {
        nodes[k].bounds = if nodes[k].count > 0 {
            leaf_boxes[k]
        } else {
            let child = nodes[k].first as usize;
            let mut b = nodes[child].bounds;
            b.merge(&nodes[child + 1].bounds);
            b
        };
    }
}

/// The slab test's comparison `enter ≤ leave` is made as `enter ≤ fl(leave · WIDEN)`,
/// WIDEN = 1 + 2^-49, so that a box the exact segment meets is never culled by rounding.
///
/// Why that suffices, for plain `from`, `to` and bounds (and ±∞ bounds). The exact segment
/// from + λ·(to − from), λ ∈ [0, 1], meets the box when e ≤ l, with e = max(0, near_x,
/// near_y, near_z), l = min(1, far_x, far_y, far_z), near and far the smaller and larger of
/// the exact slab parameters λ = (bound − from)/(to − from) of each axis. The test computes
/// fl(fl(bound − from) · fl(1/fl(to − from))): four roundings of plain quantities, none of
/// them under- or overflowing (differences of plain numbers are 0 or between 2^-252 and
/// 2^301), so each computed λ̃ = λ(1 + θ) with |θ| ≤ (1 + ε)³/(1 − ε) − 1 ≤ 4.0001ε
/// (ε = 2^-53). An axis with to − from = 0 is decided exactly: ±∞ when the segment lies
/// outside or strictly inside the slab, and no constraint when it lies on a face (see
/// [`segment_enters_box`]). min and max are monotone, so when e ≤ l: every computed near ≤ its exact value + 4.0001ε·|it|,
/// giving ẽ ≤ e(1 + 4.0001ε) (the near values below 0 stay below 0), and l̃ ≥ l(1 − 4.0001ε)
/// (l ≥ e ≥ 0, so the far values that matter are ≥ 0). Then ẽ ≤ l̃ (1 + 4.0001ε)/(1 − 4.0001ε)
/// ≤ l̃ (1 + 8.001ε) ≤ l̃ · (1 + 16ε)(1 − ε) ≤ fl(l̃ · WIDEN). When l̃ < 0 the exact l is < 0
/// too and the box is rightly culled (l̃ · WIDEN is then only smaller).
const WIDEN: f64 = 1.0 + 1.0 / (1u64 << 49) as f64;

/// Slab test of the closed segment `from + λ·dir`, λ ∈ [0, 1], against a box: the λ at
/// which it enters, or None when it misses; conservative (see [`WIDEN`]). Branch-free.
/// An axis along which the segment does not move (dir = ±0, inv_dir = ±∞) gives ±∞ exactly
/// when the segment lies inside or outside that slab, and NaN (0·∞) when it lies on one of
/// the slab's faces, i.e. inside the closed slab: that axis then constrains nothing (near
/// −∞, far +∞). (Ignoring the NaN instead would take the other bound's ±∞, which for a
/// segment on the lower face of a slab is +∞ as the near value: a box the segment touches
/// culled. A flat box, a triangle in a plane x = const, is all face.)
fn segment_enters_box(from: DVec3, inv_dir: DVec3, b: &Aabb) -> Option<f64> {
    let t0 = (b.min - from) * inv_dir;
    let t1 = (b.max - from) * inv_dir;
    let on_face = t0.is_nan_mask() | t1.is_nan_mask();
    let near = DVec3::select(on_face, DVec3::NEG_INFINITY, t0.min(t1));
    let far = DVec3::select(on_face, DVec3::INFINITY, t0.max(t1));
    let enter = near.x.max(near.y).max(near.z).max(0.0);
    let leave = far.x.min(far.y).min(far.z).min(1.0);
    (enter <= leave * WIDEN).then_some(enter)
}

/// [`segment_enters_box`] for two boxes at once, the same answers bit for bit: on x86-64 the
/// two boxes go in the two lanes of SSE2 registers (half the instructions of two calls, and
/// the box tests are most of a query). The scalar test takes each axis's near and far with
/// glam's `DVec3::min`/`max` (a comparison and a select: `minpd`/`maxpd` exactly), puts ∓∞
/// where a face gave a NaN (`cmpunordpd` and a blend), and then folds them with
/// `f64::max`/`min`, which on values without NaN are `maxpd`/`minpd`; the widened comparison
/// is the same multiplication, `mulpd`. `FACES = false` leaves out the faces' blend, for a
/// segment with no zero direction component (no NaN can arise): most segments, and the box
/// tests are most of a query. A test compares both with two calls on segments lying on box
/// faces and with zero direction components, where the NaNs arise.
#[inline(always)]
fn segment_enters_boxes<const FACES: bool>(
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
            let axis = |low: f64, high: f64, lo_b: f64, hi_b: f64, from: f64, inv: f64| {
                // Lane 0 box a, lane 1 box b: (bound − from) · inv, as the scalar test.
                let (f, i) = (_mm_set1_pd(from), _mm_set1_pd(inv));
                let t0 = _mm_mul_pd(_mm_sub_pd(_mm_set_pd(lo_b, low), f), i);
                let t1 = _mm_mul_pd(_mm_sub_pd(_mm_set_pd(hi_b, high), f), i);
                // glam's DVec3::min/max are `if x < y { x } else { y }` (and `>`): minpd and
                // maxpd exactly; on a face (a NaN in either), −∞ and +∞ as the scalar test.
                // Without a zero direction component no t is NaN (inv is finite and nonzero;
                // a bound rounded out to ±∞ gives ±∞): no face to handle.
                if !FACES {
                    return (_mm_min_pd(t0, t1), _mm_max_pd(t0, t1));
                }
                let on_face = _mm_cmpunord_pd(t0, t1);
                let pick = |face: f64, other: __m128d| {
                    _mm_or_pd(
                        _mm_and_pd(on_face, _mm_set1_pd(face)),
                        _mm_andnot_pd(on_face, other),
                    )
                };
                (
                    pick(f64::NEG_INFINITY, _mm_min_pd(t0, t1)),
                    pick(f64::INFINITY, _mm_max_pd(t0, t1)),
                )
            };
            let (near_x, far_x) = axis(a.min.x, a.max.x, b.min.x, b.max.x, from.x, inv_dir.x);
            let (near_y, far_y) = axis(a.min.y, a.max.y, b.min.y, b.max.y, from.y, inv_dir.y);
            let (near_z, far_z) = axis(a.min.z, a.max.z, b.min.z, b.max.z, from.z, inv_dir.z);
            // The same nesting as near.x.max(near.y).max(near.z).max(0.0), and for far. No
            // NaN is left, so maxpd and minpd are f64's max and min (up to the sign of a zero,
            // which orders nothing differently).
            let enter = _mm_max_pd(
                _mm_max_pd(_mm_max_pd(near_x, near_y), near_z),
                _mm_set1_pd(0.0),
            );
            let leave = _mm_min_pd(
                _mm_min_pd(_mm_min_pd(far_x, far_y), far_z),
                _mm_set1_pd(1.0),
            );
            let widened = _mm_mul_pd(leave, _mm_set1_pd(WIDEN));
            let inside = _mm_movemask_pd(_mm_cmple_pd(enter, widened));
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

/// The hit rule of §4 for the open segment `from`→`to` and the closed triangle `corners`,
/// decided exactly: the filter, and the exact predicates where it cannot decide. The queries
/// do the same inside the tree (`Occluders::hits`); the tests check this one triangle at a
/// time.
#[cfg(test)]
fn segment_hits_triangle(from: DVec3, to: DVec3, corners: &[DVec3; 3]) -> bool {
    if !(is_plain_point(from) && is_plain_point(to)) {
        return exact::segment_hits_triangle(from, to, corners);
    }
    match filter(&Query::new(from, to), &Triangle::new(corners)) {
        Verdict::Hit => true,
        Verdict::Miss => false,
        Verdict::Unsure => exact::segment_hits_triangle(from, to, corners),
    }
}

/// K = 49·2^-53: for three rounded difference vectors whose largest components in magnitude
/// are n1, n2, n3, fl(fl(fl(K·n1)·n2)·n3) bounds the error of their determinant as [`filter`]
/// evaluates it.
///
/// The proof (plain inputs: nothing under- or overflows, see [`super::exact`]). A row is
/// R̃ = fl(x − y) = R(1 + δ) componentwise, |δ| ≤ ε = 2^-53, for the exact difference R. The
/// determinant is evaluated as Σ_i R̃1_i·fl(fl(R̃2_j R̃3_k) − fl(R̃2_k R̃3_j)), summed left to
/// right: each of its six monomials r1·r2·r3 passes through at most five roundings (product,
/// minor, times r1, two sums), so the computed value differs from the determinant of the
/// rounded rows by at most γ5·Σ|monomials of R̃| (γn = nε/(1 − nε)), and that determinant
/// differs from the exact one by at most γ3·Σ|monomials of R| ≤ γ3/(1 − ε)³·Σ|monomials of R̃|:
/// in all at most 8.0001ε·Σ|monomials of R̃|. Each monomial is at most n1·n2·n3 in magnitude
/// and there are six: the error is at most 48.001ε·n1·n2·n3, and the three roundings of the
/// bound's own product (each at most a factor 1 − ε) leave 49ε·n1·n2·n3·(1 − ε)³ above that
/// by more than 2%.
const K: f64 = 49.0 * (f64::EPSILON / 2.0);

/// 2ε = 2^-52: a derived value fl(x̃ − ỹ), within |x̃ − x| ≤ b_x and |ỹ − y| ≤ b_y of exact x
/// and y, is within b_x + b_y + ε·|fl(x̃ − ỹ)| of x − y (round to nearest: |fl(z) − z| ≤
/// ε·|fl(z)|). [`filter`] adds 2ε·|fl(x̃ − ỹ)| to the bounds: twice the need, and the direct
/// bounds carry 2% over theirs, which covers the rounding of the bounds' own sums (at most
/// three of them, each a factor 1 − ε).
const TWO_EPS: f64 = f64::EPSILON;

/// A sign the filter is sure of: 1, −1, 0 (the value is exactly 0: a bound of 0 means a
/// row of zeros), or [`UNSURE`].
type Sign = i8;
const UNSURE: Sign = 2;

/// The sign of exact x, given its estimate `x` and a bound on the estimate's error (a NaN or
/// infinite bound gives UNSURE).
#[inline(always)]
fn sign(x: f64, bound: f64) -> Sign {
    if x > bound {
        1
    } else if x < -bound {
        -1
    } else if bound == 0.0 {
        0
    } else {
        UNSURE
    }
}

/// Sure and strictly opposite (UNSURE · anything is never −1).
#[inline(always)]
fn opposite(a: Sign, b: Sign) -> bool {
    a * b == -1
}

/// The filter's answer for one triangle.
enum Verdict {
    Hit,
    Miss,
    /// A sign the hit rule needs is too close to call: the exact predicates decide.
    Unsure,
}

#[inline(always)]
fn cross(a: DVec3, b: DVec3) -> DVec3 {
    DVec3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

#[inline(always)]
fn dot(a: DVec3, b: DVec3) -> f64 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// The hit rule of §4 for the query's segment p→q and a triangle abc, as Möller–Trumbore
/// lays out its arithmetic but without its divisions, every quantity a determinant of rounded
/// differences with a proven error bound ([`K`], [`TWO_EPS`]); Unsure when a sign it needs is
/// too close to call.
///
/// With E1 = b − a, E2 = c − a, S = p − a, D = q − p (exact), the five orient3d of the rule
/// (orient3d(w,x,y,z) = det[w − z; x − z; y − z]) are, by row operations on the determinants:
///   orient3d(p,q,c,a) = u = S·(D × E2),  orient3d(p,q,a,b) = v = D·(S × E1),
///   orient3d(p,q,b,c) = w = det − u − v with det = E1·(D × E2),
///   orient3d(a,b,c,p) = −t with t = E2·(S × E1),  orient3d(a,b,c,q) = det − t.
/// A hit: u, v, w all ≥ 0 or all ≤ 0 (the line meets the closed triangle), and t, det − t
/// nonzero with the same sign (p and q strictly on either side of the plane). Since
/// det = u + v + w, a u, v, w or v + w strictly opposite to det or to u rules a hit out.
/// The checks come in the order that lets most triangles go after the fewest products.
#[inline(always)]
fn filter(query: &Query, triangle: &Triangle) -> Verdict {
    let Triangle {
        origin,
        e1,
        e2,
        e1_norm,
        e2_norm,
    } = *triangle;
    let d = query.dir;
    let s = query.from - origin;
    let s_norm = max_abs(s);
    let pvec = cross(d, e2);
    let det = dot(e1, pvec);
    let u = dot(s, pvec);
    let det_bound = query.k_dir * e1_norm * e2_norm;
    let k_ds = query.k_dir * s_norm;
    let u_bound = k_ds * e2_norm;
    let (sign_det, sign_u) = (sign(det, det_bound), sign(u, u_bound));
    if opposite(sign_det, sign_u) {
        return Verdict::Miss;
    }
    // v + w.
    let r = det - u;
    let r_bound = (det_bound + u_bound) + TWO_EPS * r.abs();
    let sign_r = sign(r, r_bound);
    if opposite(sign_r, sign_det) || opposite(sign_r, sign_u) {
        return Verdict::Miss;
    }
    let qvec = cross(s, e1);
    let v = dot(d, qvec);
    let v_bound = k_ds * e1_norm;
    let sign_v = sign(v, v_bound);
    if opposite(sign_v, sign_det) || opposite(sign_v, sign_u) {
        return Verdict::Miss;
    }
    let w = r - v;
    let w_bound = (r_bound + v_bound) + TWO_EPS * w.abs();
    let sign_w = sign(w, w_bound);
    if opposite(sign_w, sign_det) || opposite(sign_w, sign_u) || opposite(sign_w, sign_v) {
        return Verdict::Miss;
    }
    // The line meets the triangle, or passes too near an edge to tell: the plane.
    let t = dot(e2, qvec);
    let t_bound = K * s_norm * e1_norm * e2_norm;
    let y = det - t;
    let y_bound = (det_bound + t_bound) + TWO_EPS * y.abs();
    let (sign_t, sign_y) = (sign(t, t_bound), sign(y, y_bound));
    if sign_t == 0 || sign_y == 0 || opposite(sign_t, sign_y) {
        return Verdict::Miss;
    }
    let edges_sure = sign_u != UNSURE && sign_v != UNSURE && sign_w != UNSURE;
    if edges_sure && sign_t == sign_y && sign_t != UNSURE {
        Verdict::Hit
    } else {
        Verdict::Unsure
    }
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
            let both = segment_enters_boxes::<true>(from, inv_dir, &a, &b);
            // Equal as numbers (a −0 for a +0 orders children the same way).
            assert_eq!(
                both, one_by_one,
                "from {from} to {to}, boxes {a:?} and {b:?}: two at once {both:?}, one at a time {one_by_one:?}"
            );
            if inv_dir.is_finite() {
                let both = segment_enters_boxes::<false>(from, inv_dir, &a, &b);
                assert_eq!(
                    both, one_by_one,
                    "from {from} to {to}, boxes {a:?} and {b:?}: two at once without faces {both:?}, one at a time {one_by_one:?}"
                );
            }
            unbounded += usize::from(!inv_dir.is_finite());
        }
        assert!(
            unbounded > 10_000,
            "only {unbounded} segments had a zero direction component"
        );
    }

    fn xorshift(state: &mut u64) -> u64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        *state
    }

    #[test]
    fn filter_never_contradicts_the_exact_predicates() {
        // Points on the small grid {−2, …, 2}³ (edges, corners and planes met exactly, all the
        // time) and the same points nudged by a few ulps or scaled by messy factors (signs
        // within a few roundings of zero). Wherever the filter decides, it must decide as the
        // exact predicates do; it may only say Unsure.
        let mut state = 0x5151_5151_2468_ACE0u64;
        let (mut decided, mut unsure, mut hits) = (0, 0, 0);
        for k in 0..300_000 {
            let point = |state: &mut u64| {
                let mut c = || {
                    let x = (xorshift(state) % 5) as f64 - 2.0;
                    match k % 3 {
                        0 => x,
                        1 => x * 0.1 + 1.7,
                        _ => {
                            let nudge = (xorshift(state) % 5) as i64 - 2;
                            f64::from_bits((x * 0.37 + 1.3).to_bits().wrapping_add(nudge as u64))
                        }
                    }
                };
                DVec3::new(c(), c(), c())
            };
            let corners = [point(&mut state), point(&mut state), point(&mut state)];
            let (from, to) = (point(&mut state), point(&mut state));
            let exact = exact::segment_hits_triangle(from, to, &corners);
            match filter(&Query::new(from, to), &Triangle::new(&corners)) {
                Verdict::Hit => {
                    assert!(exact, "filter hit, exact miss: {from} → {to}, {corners:?}")
                }
                Verdict::Miss => {
                    assert!(!exact, "filter miss, exact hit: {from} → {to}, {corners:?}")
                }
                Verdict::Unsure => unsure += 1,
            }
            decided += 1;
            hits += usize::from(exact);
        }
        assert!(
            hits > 10_000,
            "only {hits} hits among the cases: too few to test"
        );
        assert!(
            unsure > 1_000 && unsure < decided / 2,
            "the filter was unsure {unsure} times of {decided}: expected the grid's exact \
             contacts (over 1000) but most cases decided"
        );
    }

    #[test]
    fn filter_settles_messy_cases_and_is_unsure_where_a_sign_is_zero() {
        // A segment through the interior of a triangle with messy coordinates: decided. The
        // same segment moved to pass exactly through a corner: unsure (a zero the filter
        // cannot tell from a rounding), and the exact predicates say hit.
        let corners = [
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(1.3, 0.1, 0.2),
            DVec3::new(0.2, 1.7, 0.1),
        ];
        let through = |x: DVec3| (x + DVec3::new(0.0, 0.0, 1.0), x - DVec3::new(0.0, 0.0, 1.0));
        let (from, to) = through(DVec3::new(0.5, 0.6, 0.0));
        assert!(matches!(
            filter(&Query::new(from, to), &Triangle::new(&corners)),
            Verdict::Hit
        ));
        // x and y of the corner exactly; the segment is vertical, so it meets the corner.
        let (from, to) = (
            DVec3::new(corners[0].x, corners[0].y, 1.5),
            DVec3::new(corners[0].x, corners[0].y, -1.5),
        );
        assert!(matches!(
            filter(&Query::new(from, to), &Triangle::new(&corners)),
            Verdict::Unsure
        ));
        assert!(segment_hits_triangle(from, to, &corners));
    }

    /// A random box with integer corners, one of its corners, a vector `w` that leaves the box
    /// there (outward in every axis), and an odd m in 3..=13.
    fn box_corner_and_way_out(state: &mut u64) -> (Aabb, DVec3, DVec3, f64) {
        let mut int = |n: u64| (xorshift(state) % n) as f64;
        let lo = DVec3::new(int(4), int(4), int(4)) - 2.0;
        let hi = lo + DVec3::new(1.0 + int(3), 1.0 + int(3), 1.0 + int(3));
        let pick = [int(2), int(2), int(2)];
        let corner = DVec3::new(
            if pick[0] == 0.0 { lo.x } else { hi.x },
            if pick[1] == 0.0 { lo.y } else { hi.y },
            if pick[2] == 0.0 { lo.z } else { hi.z },
        );
        let outward = DVec3::new(
            if pick[0] == 0.0 { -1.0 } else { 1.0 },
            if pick[1] == 0.0 { -1.0 } else { 1.0 },
            if pick[2] == 0.0 { -1.0 } else { 1.0 },
        );
        let w = outward * DVec3::new(1.0 + int(7), 1.0 + int(7), 1.0 + int(7));
        let m = [3.0, 5.0, 7.0, 9.0, 11.0, 13.0][int(6) as usize];
        (Aabb { min: lo, max: hi }, corner, w, m)
    }

    #[test]
    fn box_test_never_culls_a_box_the_segment_touches() {
        // Segments through a corner of a box at λ = 1/m, m odd: every slab parameter is an
        // inexact division, so the computed entry and exit at the corner differ by roundings.
        // The exact segment touches the box, so it must never be culled. Counted: how often an
        // unwidened comparison would have culled it (so that the test is not vacuous).
        let mut state = 0x0F0F_1234_9876_ABCDu64;
        let mut unwidened_misses = 0;
        for _ in 0..100_000 {
            let (b, corner, w, m) = box_corner_and_way_out(&mut state);
            // from + (1/m)·(to − from) = corner exactly; from is inside, to outside.
            let (from, to) = (corner - w, corner + w * (m - 1.0));
            let inv_dir = (to - from).recip();
            assert!(
                segment_enters_box(from, inv_dir, &b).is_some(),
                "segment {from} → {to} through corner {corner} of {b:?} culled"
            );
            // From outside, through the corner at λ = 1/m and on into the box; and the box
            // that is that corner alone, which the segment only touches.
            let (from, to) = (corner + w, corner - w * (m - 1.0));
            let touch = Aabb {
                min: corner,
                max: corner,
            };
            let inv_dir = (to - from).recip();
            for bx in [b, touch] {
                assert!(
                    segment_enters_box(from, inv_dir, &bx).is_some(),
                    "segment {from} → {to} through corner {corner} of {bx:?} culled"
                );
                let both = segment_enters_boxes::<false>(from, inv_dir, &bx, &bx);
                assert!(
                    both.0.is_some() && both.1.is_some(),
                    "two at once culled {bx:?}"
                );
                let t0 = (bx.min - from) * inv_dir;
                let t1 = (bx.max - from) * inv_dir;
                let (near, far) = (t0.min(t1), t0.max(t1));
                let enter = near.x.max(near.y).max(near.z).max(0.0);
                let leave = far.x.min(far.y).min(far.z).min(1.0);
                unwidened_misses += usize::from(enter > leave);
            }
        }
        eprintln!("unwidened slab test: {unwidened_misses} of 200 000 touching boxes culled");
        assert!(
            unwidened_misses > 1_000,
            "an unwidened slab test culled only {unwidened_misses} touching boxes: the cases \
             do not exercise the rounding"
        );
    }

    #[test]
    fn box_test_keeps_a_segment_in_a_face_and_culls_one_beside_it() {
        // Segments in a face of a box (no motion along that axis): inside the closed slab,
        // never culled; flat boxes (a triangle in a plane x = const) are all face.
        for (lo, hi) in [(0.0, 1.0), (1.0, 1.0)] {
            let b = Aabb {
                min: DVec3::new(lo, 0.0, 0.0),
                max: DVec3::new(hi, 1.0, 1.0),
            };
            for x in [lo, hi] {
                for (from, to) in [
                    (DVec3::new(x, -1.0, 0.5), DVec3::new(x, 2.0, 0.5)),
                    (DVec3::new(x, 2.0, 0.5), DVec3::new(x, -1.0, 0.5)),
                    (DVec3::new(x, 0.5, 0.5), DVec3::new(x, 0.5, 0.5)),
                    (DVec3::new(x, 1.0, -1.0), DVec3::new(x, 1.0, 3.0)),
                ] {
                    let inv_dir = (to - from).recip();
                    assert!(
                        segment_enters_box(from, inv_dir, &b).is_some(),
                        "segment {from} → {to} in a face of {b:?} culled"
                    );
                    let both = segment_enters_boxes::<true>(from, inv_dir, &b, &b);
                    assert!(
                        both.0.is_some() && both.1.is_some(),
                        "two at once culled {b:?}"
                    );
                }
                // Just outside that face: culled.
                let (from, to) = (
                    DVec3::new(x + 0.5, -1.0, 0.5),
                    DVec3::new(x + 0.5, 2.0, 0.5),
                );
                if x == hi {
                    assert!(segment_enters_box(from, (to - from).recip(), &b).is_none());
                }
            }
        }
    }

    #[test]
    fn box_test_widening_is_tiny() {
        // A segment that misses the box by a millionth is culled.
        let b = Aabb {
            min: DVec3::ZERO,
            max: DVec3::ONE,
        };
        let (from, to) = (
            DVec3::new(1.000001, -1.0, 0.5),
            DVec3::new(1.000001, 2.0, 0.5),
        );
        assert!(segment_enters_box(from, (to - from).recip(), &b).is_none());
    }

    /// The triangle (0,0,0), (1,0,0), (0,1,0) in the plane z = 0.
    fn unit_triangle() -> [DVec3; 3] {
        [DVec3::ZERO, DVec3::X, DVec3::Y]
    }

    fn hits(from: DVec3, to: DVec3) -> bool {
        let answer = segment_hits_triangle(from, to, &unit_triangle());
        assert_eq!(
            answer,
            exact::segment_hits_triangle(from, to, &unit_triangle()),
            "filter and exact predicates disagree on {from} → {to}"
        );
        answer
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
    fn ranges_of_equal_codes_are_halved_and_still_agree_with_brute_force() {
        // Every triangle of the sheet six times over: runs of six equal Morton codes, more
        // than a leaf holds, which only halving the range can split.
        let (positions, triangles) = sheet(21, 1.0);
        let repeated: Vec<[u32; 3]> = triangles.iter().flat_map(|&t| [t; 6]).collect();
        tree_agrees_with_brute_force(&positions, &repeated);
        // One triangle 5 000 times: every code equal.
        let corners = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let occluders = Occluders::new(&corners, &vec![[0, 1, 2]; 5000]);
        let (from, to) = (DVec3::new(0.2, 0.2, 1.0), DVec3::new(0.2, 0.2, -1.0));
        assert!(
            occluders.blocked(7, from, to),
            "the stacked triangle blocks"
        );
        assert!(
            !occluders.blocked(0, from, to),
            "its own triangles do not block a segment from vertex 0"
        );
    }

    #[test]
    fn no_triangles_block_nothing() {
        let occluders = Occluders::new(&[DVec3::ZERO, DVec3::X], &[]);
        assert!(!occluders.blocked(0, DVec3::ZERO, DVec3::X));
        assert!(!occluders.blocked(u32::MAX, DVec3::splat(-1.0), DVec3::splat(1.0)));
    }

    /// A wavy n×n sheet over [0, 2]², scaled by `scale`.
    fn sheet(n: usize, scale: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let spacing = 2.0 / (n - 1) as f64;
        let mut positions = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let (x, y) = (i as f64 * spacing, j as f64 * spacing);
                let p = DVec3::new(x, y, 0.1 * (3.0 * x).sin() * (2.0 * y).cos());
                positions.push(p * scale);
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
        (positions, triangles)
    }

    /// Segments crossing the sheet in many directions, scaled by `scale`: odd ones start at a
    /// vertex of the sheet (`u32::MAX`: none), so that skipping that vertex's own triangles is
    /// compared too.
    fn sheet_queries(positions: &[DVec3], count: usize, scale: f64) -> Vec<(u32, DVec3, DVec3)> {
        (0..count)
            .map(|k| {
                let t = k as f64;
                let vertex = if k % 2 == 1 {
                    ((k * 7919) % positions.len()) as u32
                } else {
                    u32::MAX
                };
                let from = if vertex == u32::MAX {
                    DVec3::new(
                        (t * 0.37).sin() + 1.0,
                        (t * 0.11).cos() + 1.0,
                        0.5 * (t * 0.7).sin(),
                    ) * scale
                } else {
                    positions[vertex as usize]
                };
                let to = DVec3::new(
                    (t * 0.23).cos() + 1.0,
                    (t * 0.53).sin() + 1.0,
                    -0.5 * (t * 0.3).cos(),
                ) * scale;
                (vertex, from, to)
            })
            .collect()
    }

    /// The tree against brute force (every triangle, no boxes) on an n×n sheet.
    fn tree_agrees_with_brute_force_on_a_sheet(n: usize) {
        let (positions, triangles) = sheet(n, 1.0);
        tree_agrees_with_brute_force(&positions, &triangles);
    }

    /// The tree against brute force on triangles over [0, 2]² (the sheet's queries).
    fn tree_agrees_with_brute_force(positions: &[DVec3], triangles: &[[u32; 3]]) {
        let occluders = Occluders::new(positions, triangles);
        let mut hits_seen = 0;
        for (vertex, from, to) in sheet_queries(positions, 2000, 1.0) {
            let fast = occluders.blocked(vertex, from, to);
            let slow = occluders.blocked_brute_force(vertex, &Query::new(from, to), &mut ());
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

    #[test]
    fn coordinates_that_are_not_plain_get_the_answers_of_plain_ones() {
        // Scaling every point by a power of two scales each orient3d by its cube, exactly: the
        // answers must not change. At 2^-700 and 2^320 no coordinate is plain (Shewchuk's
        // products would underflow or overflow), so the tree answers with big integers.
        let n = 9;
        let (positions, triangles) = sheet(n, 1.0);
        let plain = Occluders::new(&positions, &triangles);
        let queries = sheet_queries(&positions, 300, 1.0);
        let answers: Vec<bool> = queries
            .iter()
            .map(|&(v, from, to)| plain.blocked(v, from, to))
            .collect();
        assert!(answers.iter().filter(|&&a| a).count() > 30);
        for scale in [2f64.powi(-700), 2f64.powi(320)] {
            let (positions, triangles) = sheet(n, scale);
            let scaled = Occluders::new(&positions, &triangles);
            for (&(v, from, to), &answer) in
                sheet_queries(&positions, 300, scale).iter().zip(&answers)
            {
                let mut counts = TestCounts::default();
                assert_eq!(
                    scaled.blocked_counted(v, from, to, &mut counts),
                    answer,
                    "scaled by {scale:e}: segment {from} → {to} from vertex {v}"
                );
                assert_eq!(counts.exact, counts.tests, "every test exact at {scale:e}");
            }
        }
    }

    #[test]
    fn a_corner_that_is_not_plain_makes_its_triangles_exact_and_keeps_the_tree_conservative() {
        // One vertex of the sheet moved to x = 1e-70 (not plain): its triangles' filter bounds
        // are infinite and the boxes holding it are rounded out to plain bounds; the tree must
        // still answer as every triangle tested by the exact predicates.
        let n = 11;
        let (mut positions, triangles) = sheet(n, 1.0);
        positions[0].x = 1e-70;
        positions[5].y = -3e-80;
        let occluders = Occluders::new(&positions, &triangles);
        let (mut exact_tests, mut hits_seen) = (0, 0);
        for (vertex, from, to) in sheet_queries(&positions, 2000, 1.0) {
            let mut counts = TestCounts::default();
            let fast = occluders.blocked_counted(vertex, from, to, &mut counts);
            let slow = triangles.iter().any(|t| {
                !t.contains(&vertex)
                    && exact::segment_hits_triangle(from, to, &t.map(|k| positions[k as usize]))
            });
            assert_eq!(fast, slow, "segment {from} → {to} from vertex {vertex}");
            exact_tests += counts.exact;
            hits_seen += usize::from(fast);
        }
        assert!(
            hits_seen > 100 && exact_tests > 0,
            "{hits_seen} hits, {exact_tests} exact tests"
        );
    }
}
