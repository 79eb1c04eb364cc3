//! The joints' motion over the frames, and the sums over the frames that give every vertex's
//! Gram matrix `G_jk = Σ_t (M_j(t) v)·(M_k(t) v)` without visiting the frames again.
//!
//! With `h = (v, 1)` and M_j(t) the 3×4 affine transform, `(M_j h)·(M_k h) = hᵀ M_jᵀ M_k h`,
//! so `G_jk = hᵀ S_jk h` with `S_jk` the symmetric part of `Σ_t M_jᵀ M_k`: 10 numbers a pair
//! of joints, made once; a vertex then pays 10 multiply-adds a pair of its joints. The
//! reduction only ever uses G on differences of weights (`d = a − w`, `Σ d = 0`), where a
//! translation common to all joints at a frame cancels: the matrices used for G are taken about
//! the figure's centre c and have the centre's own path (where joint 0 carries c) taken off, so
//! that the numbers summed are the size of the figure, not of the ground it travels over.

use glam::DVec3;
use rayon::prelude::*;

use super::Joints;
use crate::model::motion::Bvh;
use crate::model::skeleton::{world_transforms, Skeleton};

/// Joint counts up to this get the table of pair sums (32 896 pairs); a larger skeleton's
/// vertices sum their Gram matrices over the frames themselves.
const MAX_TABLE_JOINTS: usize = 256;

/// A 3×4 affine transform: the columns x, y, z and the translation.
pub(super) type Affine = [DVec3; 4];

fn apply(m: &Affine, v: DVec3) -> DVec3 {
    m[0] * v.x + m[1] * v.y + m[2] * v.z + m[3]
}

/// Every joint's transform at every frame.
pub(super) struct JointMotion {
    joint_count: usize,
    frame_count: usize,
    /// `M_j(t)` at `t * J + j`: the program's own (its first bone's `M_b`, spec §3), its
    /// columns x, y, z and the translation one after the other.
    matrices: Vec<[f64; 12]>,
    /// The translation of the same about the centre, the centre's path taken off (module
    /// docs); its columns x, y, z are `matrices`'.
    centred_translations: Vec<DVec3>,
    centre: DVec3,
}

impl JointMotion {
    pub(super) fn new(
        skeleton: &Skeleton,
        bvh: &Bvh,
        joints: &Joints,
        positions: &[DVec3],
    ) -> JointMotion {
        let (min, max) = positions.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(min, max), &p| (min.min(p), max.max(p)),
        );
        let centre = if positions.is_empty() {
            DVec3::ZERO
        } else {
            (min + max) / 2.0
        };
        let j = joints.count();
        let mut matrices = vec![[0.0; 12]; bvh.frame_count * j];
        let mut centred_translations = vec![DVec3::ZERO; bvh.frame_count * j];
        // Each frame fills its own rows of both tables.
        matrices
            .par_chunks_mut(j.max(1))
            .zip(centred_translations.par_chunks_mut(j.max(1)))
            .enumerate()
            .for_each(|(f, (flat, about_centre))| {
                // M_b = G_p(t) · G_p(rest)⁻¹ (spec §3) for the joints p alone.
                let world = world_transforms(bvh, Some(bvh.frame(f)));
                let mut path = centre;
                for (k, &p) in joints.nodes.iter().enumerate() {
                    let m = world[p] * skeleton.rest_world_inverse[p];
                    let m: Affine = [
                        m.x_axis.truncate(),
                        m.y_axis.truncate(),
                        m.z_axis.truncate(),
                        m.w_axis.truncate(),
                    ];
                    for (c, column) in m.iter().enumerate() {
                        flat[k][3 * c..3 * c + 3].copy_from_slice(&column.to_array());
                    }
                    // The first joint carries the centre along its path.
                    let carried = apply(&m, centre);
                    if k == 0 {
                        path = carried;
                    }
                    about_centre[k] = carried - path;
                }
            });
        JointMotion {
            joint_count: j,
            frame_count: bvh.frame_count,
            matrices,
            centred_translations,
            centre,
        }
    }

    pub(super) fn frame_count(&self) -> usize {
        self.frame_count
    }

    /// `Σ_j x_j M_j(t) v` for the (joint, x) of `blend` (inlined into the AVX2 loop of the
    /// largest difference).
    #[inline(always)]
    pub(super) fn carry_blend(&self, t: usize, blend: &[(u32, f64)], v: DVec3) -> DVec3 {
        let frame = &self.matrices[t * self.joint_count..(t + 1) * self.joint_count];
        // The 12 numbers of each matrix in one flat array, so that the sum is vectorised.
        let mut m = [0.0; 12];
        for &(j, x) in blend {
            for (sum, &c) in m.iter_mut().zip(&frame[j as usize]) {
                *sum += c * x;
            }
        }
        let column = |k: usize| DVec3::new(m[3 * k], m[3 * k + 1], m[3 * k + 2]);
        column(0) * v.x + column(1) * v.y + column(2) * v.z + column(3)
    }

    /// Joint `j`'s centred transform at frame `t` applied to `centred` (a rest position about
    /// the centre, [`Self::centred`]): where the joint carries it, less the centre's path.
    pub(super) fn centred_carry(&self, t: usize, j: u32, centred: DVec3) -> DVec3 {
        apply(&self.centred_at(t, j), centred)
    }

    /// `v` about the centre, as the centred matrices take it.
    pub(super) fn centred(&self, v: DVec3) -> DVec3 {
        v - self.centre
    }

    fn centred_at(&self, t: usize, j: u32) -> Affine {
        let at = t * self.joint_count + j as usize;
        let m = &self.matrices[at];
        let column = |k: usize| DVec3::new(m[3 * k], m[3 * k + 1], m[3 * k + 2]);
        [
            column(0),
            column(1),
            column(2),
            self.centred_translations[at],
        ]
    }
}

/// The pair sums `S_jk` (j ≤ k), 10 numbers each: `S00 S11 S22 S33 S01 S02 S03 S12 S13 S23`.
pub(super) struct Moments {
    joint_count: usize,
    /// Pair (j, k), j ≤ k, at `j(2J + 1 − j)/2 + (k − j)` (row j of the upper triangle
    /// starts after the J + (J − 1) + … entries of the rows above it); empty when there are more than
    /// [`MAX_TABLE_JOINTS`] joints.
    pairs: Vec<[f64; 10]>,
}

impl Moments {
    pub(super) fn new(motion: &JointMotion) -> Moments {
        let n = motion.joint_count;
        if n > MAX_TABLE_JOINTS {
            return Moments {
                joint_count: n,
                pairs: Vec::new(),
            };
        }
        // All the sums at once as one product: X's column 4j + r holds column r of joint j's
        // centred matrix at every frame (x, y, z after one another), so (XᵀX) at (4j + r,
        // 4k + c) is Σ_t M_j[r]·M_k[c]. On one thread: faer's parallel product (or two halves
        // on rayon's threads) made the parallel stages after it slower by more than it saved
        // (person-small: 4 ms of the reduction's 17 in the program).
        let frames = motion.frame_count;
        let mut x = faer::Mat::<f64>::zeros(3 * frames, 4 * n);
        for j in 0..n {
            for r in 0..4 {
                let column = x
                    .col_mut(4 * j + r)
                    .try_as_col_major_mut()
                    .expect("contiguous");
                let column = column.as_slice_mut();
                for t in 0..frames {
                    let m = motion.centred_at(t, j as u32)[r];
                    column[3 * t..3 * t + 3].copy_from_slice(&m.to_array());
                }
            }
        }
        // XᵀX is symmetric: its upper triangle is all the pairs j ≤ k need.
        let mut product = faer::Mat::<f64>::zeros(4 * n, 4 * n);
        faer::linalg::matmul::triangular::matmul(
            product.as_mut(),
            faer::linalg::matmul::triangular::BlockStructure::TriangularUpper,
            faer::Accum::Replace,
            x.transpose(),
            faer::linalg::matmul::triangular::BlockStructure::Rectangular,
            x.as_ref(),
            faer::linalg::matmul::triangular::BlockStructure::Rectangular,
            1.0,
            faer::Par::Seq,
        );
        let pairs = (0..n)
            .flat_map(|j| (j..n).map(move |k| (j, k)))
            .map(|(j, k)| {
                ENTRIES.map(|(r, c)| {
                    let p = |r: usize, c: usize| {
                        let (a, b) = (4 * j + r, 4 * k + c);
                        product[(a.min(b), a.max(b))]
                    };
                    if r == c {
                        p(r, r)
                    } else {
                        0.5 * (p(r, c) + p(c, r))
                    }
                })
            })
            .collect();
        Moments {
            joint_count: n,
            pairs,
        }
    }

    fn pair(&self, j: u32, k: u32) -> &[f64; 10] {
        let (j, k) = if j <= k { (j, k) } else { (k, j) };
        let (j, k, n) = (j as usize, k as usize, self.joint_count);
        &self.pairs[j * (2 * n + 1 - j) / 2 + (k - j)]
    }

    /// Fills `gram` (row-major `n × n`, n = `joints.len()`) with `G_jk` of the vertex at
    /// `centred` (its rest position about the centre).
    pub(super) fn gram(
        &self,
        motion: &JointMotion,
        centred: DVec3,
        joints: &[u32],
        gram: &mut [f64],
    ) {
        let n = joints.len();
        if self.pairs.is_empty() {
            return gram_over_frames(motion, centred, joints, gram);
        }
        let DVec3 { x, y, z } = centred;
        let monomials = [
            x * x,
            y * y,
            z * z,
            1.0,
            2.0 * x * y,
            2.0 * x * z,
            2.0 * x,
            2.0 * y * z,
            2.0 * y,
            2.0 * z,
        ];
        for p in 0..n {
            for q in p..n {
                let s = self.pair(joints[p], joints[q]);
                let g: f64 = s.iter().zip(&monomials).map(|(s, m)| s * m).sum();
                gram[p * n + q] = g;
                gram[q * n + p] = g;
            }
        }
    }
}

/// The entries (r, c) of a pair's symmetric 4×4 sum, in the order of [`Moments::pairs`].
const ENTRIES: [(usize, usize); 10] = [
    (0, 0),
    (1, 1),
    (2, 2),
    (3, 3),
    (0, 1),
    (0, 2),
    (0, 3),
    (1, 2),
    (1, 3),
    (2, 3),
];

/// `G_jk` summed over the frames directly (skeletons too large for the pair table, and the
/// check of the table in the tests).
pub(super) fn gram_over_frames(
    motion: &JointMotion,
    centred: DVec3,
    joints: &[u32],
    gram: &mut [f64],
) {
    let n = joints.len();
    gram[..n * n].fill(0.0);
    let mut carried = vec![DVec3::ZERO; n];
    for t in 0..motion.frame_count {
        for (y, &j) in carried.iter_mut().zip(joints) {
            *y = apply(&motion.centred_at(t, j), centred);
        }
        for p in 0..n {
            for q in p..n {
                gram[p * n + q] += carried[p].dot(carried[q]);
            }
        }
    }
    for p in 0..n {
        for q in 0..p {
            gram[p * n + q] = gram[q * n + p];
        }
    }
}
