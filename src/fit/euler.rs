//! Rotations as a joint's rotation channels say them (spec §3: the rotation channels multiplied
//! in the order listed, column vectors, degrees): a rotation turned back into channel values,
//! for any order of the three axes, and, for a joint with fewer (or repeated) rotation
//! channels, the values that come nearest. Of the two triples that give the same rotation, the
//! one nearer the previous frame's values is taken, and each angle is moved by whole turns to
//! lie nearest its previous value, so the curves stay smooth.

use glam::{DMat3, DQuat, DVec3};

use crate::model::motion::Channel;

/// The rotation of angles `degrees` about `axes` (0 = x, 1 = y, 2 = z), multiplied in order.
pub fn compose(axes: &[usize], degrees: &[f64]) -> DQuat {
    axes.iter()
        .zip(degrees)
        .fold(DQuat::IDENTITY, |q, (&axis, &d)| {
            q * about(axis, d.to_radians())
        })
}

fn about(axis: usize, radians: f64) -> DQuat {
    match axis {
        0 => DQuat::from_rotation_x(radians),
        1 => DQuat::from_rotation_y(radians),
        _ => DQuat::from_rotation_z(radians),
    }
}

/// The axes of the rotation channels of `channels`, in order.
pub fn rotation_axes(channels: &[Channel]) -> Vec<usize> {
    channels
        .iter()
        .filter(|c| c.is_rotation())
        .map(|c| c.axis())
        .collect()
}

/// Angles (degrees) about `axes` whose product is `rotation` (or comes nearest it), near
/// `previous`.
pub fn decompose(rotation: DQuat, axes: &[usize], previous: &[f64]) -> Vec<f64> {
    let distinct =
        axes.len() == 3 && axes[0] != axes[1] && axes[1] != axes[2] && axes[0] != axes[2];
    let angles = if distinct {
        let [first, second] = tait_bryan(rotation, [axes[0], axes[1], axes[2]]);
        let distance = |a: &[f64; 3]| -> f64 {
            a.iter()
                .zip(previous)
                .map(|(x, p)| wrap_near(*x, *p) - p)
                .map(|d| d * d)
                .sum()
        };
        if distance(&second) < distance(&first) {
            second.to_vec()
        } else {
            first.to_vec()
        }
    } else {
        nearest(rotation, axes, previous)
    };
    angles
        .iter()
        .zip(previous)
        .map(|(&a, &p)| wrap_near(a, p))
        .collect()
}

/// `angle` moved by whole turns to lie within half a turn of `near`.
fn wrap_near(angle: f64, near: f64) -> f64 {
    angle - 360.0 * ((angle - near) / 360.0).round()
}

/// The two triples (degrees) about three distinct axes `i, j, k` whose product
/// `R_i(a) R_j(b) R_k(c)` is `rotation`.
fn tait_bryan(rotation: DQuat, [i, j, k]: [usize; 3]) -> [[f64; 3]; 2] {
    let m = DMat3::from_quat(rotation);
    let r = |row: usize, col: usize| m.col(col)[row];
    // +1 for the cyclic orders (xyz, yzx, zxy), −1 for the others.
    let sign = if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
    let sin_b = (sign * r(i, k)).clamp(-1.0, 1.0);
    let cos_b = r(i, i).hypot(r(i, j));
    let b = sin_b.atan2(cos_b);
    let (a, c) = if cos_b > 1e-9 {
        (
            (-sign * r(j, k)).atan2(r(k, k)),
            (-sign * r(i, j)).atan2(r(i, i)),
        )
    } else {
        // Gimbal lock: only a ± c is decided; c = 0.
        ((sign * r(k, j)).atan2(r(j, j)), 0.0)
    };
    let first = [a, b, c].map(f64::to_degrees);
    let second = [
        a + std::f64::consts::PI,
        std::f64::consts::PI - b,
        c + std::f64::consts::PI,
    ]
    .map(f64::to_degrees);
    [first, second]
}

/// For any other set of rotation channels: the angles whose product comes nearest `rotation`
/// (the smallest angle between them), by Gauss–Newton steps from `previous`.
fn nearest(rotation: DQuat, axes: &[usize], previous: &[f64]) -> Vec<f64> {
    let mut angles: Vec<f64> = previous.to_vec();
    if axes.is_empty() {
        return angles;
    }
    for _ in 0..30 {
        let current = compose(axes, &angles);
        // The residual rotation as a small rotation vector, and each angle's effect on it.
        let residual = quat_log(rotation * current.inverse());
        let mut jacobian = Vec::with_capacity(axes.len());
        let mut before = DQuat::IDENTITY;
        for (k, &axis) in axes.iter().enumerate() {
            let mut unit = DVec3::ZERO;
            unit[axis] = 1.0;
            jacobian.push(before * unit);
            before *= about(axis, angles[k].to_radians());
        }
        let step = least_squares(&jacobian, residual);
        for (a, s) in angles.iter_mut().zip(&step) {
            *a += s.to_degrees();
        }
        if residual.length() < 1e-12 {
            break;
        }
    }
    angles
}

/// The rotation vector (axis × angle) of `q`.
fn quat_log(q: DQuat) -> DVec3 {
    let q = if q.w < 0.0 { -q } else { q };
    let (axis, angle) = q.to_axis_angle();
    axis * angle
}

/// The `x` (one per column) minimising |Σ xᵢ colᵢ − target|, for up to three columns.
fn least_squares(columns: &[DVec3], target: DVec3) -> Vec<f64> {
    let n = columns.len();
    let mut normal = [[0.0; 3]; 3];
    let mut right = [0.0; 3];
    for i in 0..n {
        right[i] = columns[i].dot(target);
        for j in 0..n {
            normal[i][j] = columns[i].dot(columns[j]);
        }
        normal[i][i] += 1e-12;
    }
    // Gaussian elimination on the small symmetric system.
    for p in 0..n {
        for r in p + 1..n {
            let f = normal[r][p] / normal[p][p];
            let pivot = normal[p];
            for (cell, above) in normal[r].iter_mut().zip(pivot).skip(p) {
                *cell -= f * above;
            }
            right[r] -= f * right[p];
        }
    }
    let mut x = vec![0.0; n];
    for p in (0..n).rev() {
        let sum: f64 = (p + 1..n).map(|c| normal[p][c] * x[c]).sum();
        x[p] = (right[p] - sum) / normal[p][p];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec4;

    const ORDERS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];

    /// The same rotation to 1e-9 in every component (q and −q are one rotation).
    fn same(a: DQuat, b: DQuat) -> bool {
        let (a, b) = (DVec4::from(a), DVec4::from(b));
        (a - b).length().min((a + b).length()) < 1e-9
    }

    #[test]
    fn every_order_of_three_axes_gives_back_the_rotation() {
        let samples = [
            [10.0, 20.0, 30.0],
            [-170.0, 85.0, 60.0],
            [45.0, -89.9999, 12.0],
            [0.0, 90.0, 0.0],
            [123.0, -45.0, -160.0],
        ];
        for axes in ORDERS {
            for angles in samples {
                let rotation = compose(&axes, &angles);
                let back = decompose(rotation, &axes, &[0.0; 3]);
                let again = compose(&axes, &back);
                assert!(same(again, rotation), "{axes:?} {angles:?}: found {back:?}");
            }
        }
    }

    #[test]
    fn the_triple_nearest_the_previous_frame_is_taken() {
        let axes = [2, 1, 0];
        let rotation = compose(&axes, &[170.0, 10.0, 0.0]);
        let near = decompose(rotation, &axes, &[175.0, 5.0, 0.0]);
        assert!(
            (near[0] - 170.0).abs() < 1e-9 && (near[1] - 10.0).abs() < 1e-9,
            "{near:?}"
        );
        let wrapped = decompose(
            compose(&axes, &[-179.0, 0.0, 0.0]),
            &axes,
            &[178.0, 0.0, 0.0],
        );
        assert!(
            (wrapped[0] - 181.0).abs() < 1e-9,
            "whole turns added: {wrapped:?}"
        );
    }

    #[test]
    fn fewer_channels_come_as_near_as_they_can() {
        let rotation = compose(&[1], &[33.0]);
        let found = decompose(rotation, &[1], &[0.0]);
        assert!((found[0] - 33.0).abs() < 1e-6, "{found:?}");
        let repeated = [2, 0, 2];
        let target = compose(&repeated, &[20.0, 40.0, -30.0]);
        let found = decompose(target, &repeated, &[0.0, 10.0, 0.0]);
        assert!(same(compose(&repeated, &found), target), "ZXZ: {found:?}");
    }
}
