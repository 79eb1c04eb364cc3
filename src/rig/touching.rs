//! Where pieces touch (spec §16, `--weights robust`): where the open borders of two pieces
//! meet — a head whose neck ring sits on the body's open neck, a body cut into pieces at its
//! joints — they are joined in the mesh graph, so that the weights (the solve of §4 over L)
//! run on across instead of each piece being solved alone and the two sides meeting with
//! different weights. A vertex on an open edge (an edge of one triangle) is joined to the
//! nearest border vertices of other pieces within `reach` (up to eight). Closed pieces (eyes,
//! joint balls), a layer's hem lying on the body's surface (a jacket: the body, not the
//! jacket, decides the body's weights) and the inside of a piece are left as they are:
//! fingers that lie against a thigh are not joined to it.

use std::collections::HashMap;

use glam::DVec3;

/// How many border vertices of other pieces a border vertex is joined to, the nearest first.
/// Its own piece gives it about half a ring of neighbours; the solve's heat term pins each
/// side to its own closest bones, so the join needs about as much weight again to carry the
/// weights across. The waist cut of tests/weights_robust.rs (mean / max jump of a vertex's
/// row against its copy across the cut, §4: 0.74 / 1.35): one join within 2 % of the height
/// 0.28 / 0.70; up to 6 within 2 %, 0.100 / 0.32; up to 8 within 3 %, 0.066 / 0.24; up to 12,
/// no better.
const ACROSS: usize = 8;

/// The extra edges of the mesh graph where pieces touch, each `[a, b]` with `a < b`, sorted,
/// none that is an edge already (the two ends are of different pieces).
pub fn touching_edges(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    component: &[u32],
    reach: f64,
) -> Vec<[u32; 2]> {
    let pieces = component.iter().max().map_or(0, |&c| c + 1);
    if pieces < 2 || reach <= 0.0 || !reach.is_finite() {
        return Vec::new();
    }
    let border = border_vertices(positions.len(), triangles);
    if border.is_empty() {
        return Vec::new();
    }
    let cell = |p: DVec3| {
        let c = (p / reach).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    };
    // Only borders are joined, to borders: the grid holds the border vertices alone.
    let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
    for &v in &border {
        let p = positions[v as usize];
        if p.is_finite() {
            grid.entry(cell(p)).or_default().push(v);
        }
    }
    let mut edges: Vec<[u32; 2]> = border
        .iter()
        .flat_map(|&v| {
            let p = positions[v as usize];
            let (x, y, z) = cell(p);
            let mut near: Vec<(f64, u32)> = Vec::new();
            for key in (-1..=1).flat_map(|dx| {
                (-1..=1).flat_map(move |dy| (-1..=1).map(move |dz| (x + dx, y + dy, z + dz)))
            }) {
                for &w in grid.get(&key).into_iter().flatten() {
                    if component[w as usize] == component[v as usize] {
                        continue;
                    }
                    let d = positions[w as usize].distance(p);
                    if d <= reach {
                        near.push((d, w));
                    }
                }
            }
            near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            near.truncate(ACROSS);
            near.into_iter().map(move |(_, w)| [v.min(w), v.max(w)])
        })
        .collect();
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// The vertices on an open edge (an edge of exactly one triangle), ascending.
fn border_vertices(vertex_count: usize, triangles: &[[u32; 3]]) -> Vec<u32> {
    let mut uses: HashMap<[u32; 2], u32> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a != b {
                *uses.entry([a.min(b), a.max(b)]).or_default() += 1;
            }
        }
    }
    let mut on_border = vec![false; vertex_count];
    for (&[a, b], &n) in &uses {
        if n == 1 {
            on_border[a as usize] = true;
            on_border[b as usize] = true;
        }
    }
    (0..vertex_count as u32)
        .filter(|&v| on_border[v as usize])
        .collect()
}

/// `edges` (sorted, each `a < b`) and `extra` (the same) as one sorted list.
pub fn merged(edges: &[[u32; 2]], extra: &[[u32; 2]]) -> Vec<[u32; 2]> {
    let mut all = Vec::with_capacity(edges.len() + extra.len());
    all.extend_from_slice(edges);
    all.extend_from_slice(extra);
    all.sort_unstable();
    all.dedup();
    all
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two squares of two triangles side by side, 0.01 apart: the facing borders are joined,
    /// each vertex to the nearest one across (within the reach); within one piece nothing is
    /// added.
    #[test]
    fn facing_borders_of_two_pieces_are_joined_and_nothing_else() {
        let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        let positions = vec![
            p(0.0, 0.0),
            p(1.0, 0.0),
            p(1.0, 1.0),
            p(0.0, 1.0),
            p(1.01, 0.0),
            p(2.0, 0.0),
            p(2.0, 1.0),
            p(1.01, 1.0),
        ];
        let triangles = [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
        let component = [0, 0, 0, 0, 1, 1, 1, 1];
        let edges = touching_edges(&positions, &triangles, &component, 0.05);
        assert_eq!(edges, vec![[1, 4], [2, 7]]);
        let one_piece = [0; 8];
        assert!(touching_edges(&positions, &triangles, &one_piece, 0.05).is_empty());
        assert!(touching_edges(&positions, &triangles, &component, 0.001).is_empty());
    }
}
