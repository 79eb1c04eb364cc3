//! Pieces carried by the surface they sit on (spec §16, `--weights robust`): a piece with no
//! bone inside it — an eye in its socket, a bolt on a robot's head, a button, a cap over a
//! joint — moves as the nearest surface of the pieces with bones does. Each of its vertices
//! takes the rows of W of the [`NEAREST`] nearest vertices of those pieces, averaged with
//! weights 1/d², so its rows sum to 1 as theirs do and vary smoothly over it.

use std::collections::HashMap;

use glam::DVec3;

/// How many vertices of the pieces with bones a carried vertex takes its weights from.
pub const NEAREST: usize = 8;

/// Replaces the rows of W (column-major, a row per position) of the `carried` vertices by
/// the 1/d²-weighted mean of the rows of their [`NEAREST`] nearest vertices that are not
/// carried. Nothing changes when every vertex is carried, or none.
pub fn carry(weights: &mut [f64], positions: &[DVec3], carried: &[bool], height: f64) {
    let vertex_count = positions.len();
    if vertex_count == 0 || !carried.contains(&true) || !carried.contains(&false) {
        return;
    }
    let bone_count = weights.len() / vertex_count;
    // Cells of about two vertex spacings of a surface of N vertices (its area about the
    // height squared), so that a cell holds a few of them.
    let sources = carried.iter().filter(|&&c| !c).count() as f64;
    let cell = if height > 0.0 && height.is_finite() {
        2.0 * height / sources.sqrt()
    } else {
        1.0
    };
    let key = |p: DVec3| {
        let c = (p / cell).floor();
        [c.x as i64, c.y as i64, c.z as i64]
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (v, &p) in positions.iter().enumerate() {
        if !carried[v] && p.is_finite() {
            grid.entry(key(p)).or_default().push(v as u32);
        }
    }
    let occupied = grid.len();
    let floor = (1e-9 * cell).powi(2);
    let mut rows = Vec::new();
    for (v, &p) in positions.iter().enumerate() {
        if !carried[v] || !p.is_finite() {
            continue;
        }
        // Shells of cells round p, until NEAREST are found and no nearer one can lie beyond
        // (a vertex in shell r + 1 is at least r cells away), or every cell was seen.
        let centre = key(p);
        let mut near: Vec<(f64, u32)> = Vec::new();
        let mut seen = 0;
        for r in 0i64.. {
            for x in -r..=r {
                for y in -r..=r {
                    for z in -r..=r {
                        if x.abs().max(y.abs()).max(z.abs()) != r {
                            continue;
                        }
                        if let Some(list) = grid.get(&[centre[0] + x, centre[1] + y, centre[2] + z])
                        {
                            seen += 1;
                            near.extend(
                                list.iter().map(|&w| (positions[w as usize].distance(p), w)),
                            );
                        }
                    }
                }
            }
            let order = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
            if near.len() > NEAREST {
                near.select_nth_unstable_by(NEAREST - 1, order);
                near.truncate(NEAREST);
            }
            near.sort_by(order);
            let complete = near.len() == NEAREST && near[NEAREST - 1].0 <= r as f64 * cell;
            if complete || seen == occupied {
                break;
            }
        }
        let mut row = vec![0.0; bone_count];
        let mut total = 0.0;
        for &(d, w) in &near {
            let share = 1.0 / (d * d + floor);
            total += share;
            for (j, value) in row.iter_mut().enumerate() {
                *value += share * weights[j * vertex_count + w as usize];
            }
        }
        rows.push((v, row.into_iter().map(|x| x / total).collect::<Vec<f64>>()));
    }
    for (v, row) in rows {
        for (j, value) in row.into_iter().enumerate() {
            weights[j * vertex_count + v] = value;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_carried_vertex_takes_the_rows_of_its_nearest_uncarried_vertices() {
        // Vertices 0..8 on a line along x with rows (x/8, 1 − x/8); vertex 9 carried, just
        // beside vertex 2; vertex 10 carried, far beyond the end.
        let mut positions: Vec<DVec3> = (0..9).map(|x| DVec3::new(x as f64, 0.0, 0.0)).collect();
        positions.push(DVec3::new(2.0, 0.001, 0.0));
        positions.push(DVec3::new(100.0, 0.0, 0.0));
        let n = positions.len();
        let mut weights = vec![0.0; 2 * n];
        for v in 0..9 {
            weights[v] = v as f64 / 8.0;
            weights[n + v] = 1.0 - v as f64 / 8.0;
        }
        weights[9] = 0.9;
        weights[10] = 0.9;
        let mut carried = vec![false; n];
        carried[9] = true;
        carried[10] = true;
        carry(&mut weights, &positions, &carried, 10.0);
        assert!(
            (weights[9] - 0.25).abs() < 1e-3,
            "beside vertex 2 (0.25): {}",
            weights[9]
        );
        for v in [9, 10] {
            assert!(
                (weights[v] + weights[n + v] - 1.0).abs() < 1e-12,
                "row {v} sums to 1"
            );
        }
        assert!(
            weights[10] > 0.5,
            "the far one takes the rows near its end: {}",
            weights[10]
        );
        assert_eq!(weights[3], 3.0 / 8.0, "rows not carried stay");
    }
}
