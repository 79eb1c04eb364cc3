//! The graph of the mesh (spec §4): the adjacency A of its edges, the Laplacian
//! L = Δ(A·1) − A written to L.out, and the connected pieces, which decide where the
//! fallback of §4 applies. In: the vertex count and every edge once; out: [`Laplacian`] and
//! each vertex's piece.

/// L = Δ(A·1) − A in compressed rows (columns ascending, diagonal included where nonzero).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Laplacian {
    pub row_start: Vec<usize>,
    pub columns: Vec<u32>,
    pub values: Vec<f64>,
}

impl Laplacian {
    /// Row i as (column, value) pairs.
    pub fn row(&self, i: usize) -> impl Iterator<Item = (u32, f64)> + '_ {
        let range = self.row_start[i]..self.row_start[i + 1];
        self.columns[range.clone()]
            .iter()
            .copied()
            .zip(self.values[range].iter().copied())
    }

    /// From the mesh edges (each once, smaller index first).
    pub fn from_edges(vertex_count: usize, edges: &[[u32; 2]]) -> Laplacian {
        let mut degree = vec![0u32; vertex_count];
        for &[a, b] in edges {
            degree[a as usize] += 1;
            degree[b as usize] += 1;
        }
        let mut row_start = Vec::with_capacity(vertex_count + 1);
        row_start.push(0usize);
        for (i, &d) in degree.iter().enumerate() {
            let diagonal = usize::from(d > 0);
            row_start.push(row_start[i] + d as usize + diagonal);
        }
        let nnz = row_start[vertex_count];
        let mut columns = vec![0u32; nnz];
        let mut values = vec![0.0; nnz];
        let mut fill: Vec<usize> = row_start[..vertex_count].to_vec();
        for &[a, b] in edges {
            for (row, col) in [(a, b), (b, a)] {
                let k = fill[row as usize];
                columns[k] = col;
                values[k] = -1.0;
                fill[row as usize] += 1;
            }
        }
        for (i, &d) in degree.iter().enumerate() {
            if d > 0 {
                let k = fill[i];
                columns[k] = i as u32;
                values[k] = d as f64;
            }
        }
        // Sort each row by column in place (rows are short and insertion order is almost
        // sorted: only the diagonal, appended last, is usually out of place).
        for i in 0..vertex_count {
            let range = row_start[i]..row_start[i + 1];
            sort_by_index(&mut columns[range.clone()], &mut values[range]);
        }
        Laplacian {
            row_start,
            columns,
            values,
        }
    }
}

/// Sorts `index` ascending, moving `value` along: insertion sort, linear on the nearly sorted
/// short rows it gets, and no allocation (a million rows each collected into a Vec of pairs
/// cost more than the sort).
fn sort_by_index<I: Copy + Ord>(index: &mut [I], value: &mut [f64]) {
    for k in 1..index.len() {
        let (key, v) = (index[k], value[k]);
        let mut at = k;
        while at > 0 && index[at - 1] > key {
            index[at] = index[at - 1];
            value[at] = value[at - 1];
            at -= 1;
        }
        index[at] = key;
        value[at] = v;
    }
}

/// The connected piece of each vertex in the graph of mesh edges (union–find).
pub fn connected_components(vertex_count: usize, edges: &[[u32; 2]]) -> Vec<u32> {
    let mut parent: Vec<u32> = (0..vertex_count as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let up = parent[parent[x as usize] as usize];
            parent[x as usize] = up;
            x = up;
        }
        x
    }
    for &[a, b] in edges {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra != rb {
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
    }
    let mut label = vec![u32::MAX; vertex_count];
    let mut next = 0;
    (0..vertex_count as u32)
        .map(|i| {
            let root = find(&mut parent, i) as usize;
            if label[root] == u32::MAX {
                label[root] = next;
                next += 1;
            }
            label[root]
        })
        .collect()
}
