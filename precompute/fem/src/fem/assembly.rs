//! Sparse assembly over the free DOFs: K = Σₑ Pₑᵀ Kₑ Pₑ, f = Σₑ Pₑᵀ fₑ, with Pₑ the
//! element's selection of (free) DOFs.
//!
//! The CSC pattern of K (both triangles stored, so K is usable as is for matrix–vector
//! products; the Cholesky reads only the lower one) is computed once, together with the map
//! from every element-matrix entry to its slot in the CSC values array. The map is stored
//! transposed, as a gather list per slot: assembly computes all element matrices in parallel
//! into a flat buffer, then every slot sums its own contributions in a fixed order. No two
//! threads write the same slot, so there are no atomics or colouring, and the sums are
//! bit-for-bit deterministic regardless of the thread count.

use super::FemError;
use super::element::ELEMENT_ENTRIES;
use faer::sparse::SymbolicSparseColMat;
use rayon::prelude::*;

/// Slots summed per rayon task: small enough to balance, large enough to amortise.
const SLOT_CHUNK: usize = 4096;

/// Sparsity pattern of the free-DOF stiffness and its gather maps.
#[derive(Debug, Clone)]
pub(crate) struct Pattern {
    /// CSC structure, `free × free`, rows sorted in each column.
    pub symbolic: SymbolicSparseColMat<usize>,
    /// `gather_src[gather_ptr[s]..gather_ptr[s+1]]`: the element-buffer entries
    /// (`144 e + 12 r + c`) that sum into CSC slot `s`.
    pub gather_ptr: Vec<usize>,
    pub gather_src: Vec<u32>,
    /// Slot of the diagonal entry of each free DOF.
    pub diag_slot: Vec<usize>,
    /// `node_src[node_ptr[i]..node_ptr[i+1]]`: the (tet, vertex) pairs `4 t + a` of node i.
    pub node_ptr: Vec<usize>,
    pub node_src: Vec<u32>,
}

impl Pattern {
    /// Build the pattern for `tets` over `node_count` nodes with the DOF → free index map
    /// `dof_to_free` (`usize::MAX` for fixed DOFs).
    pub fn new(
        tets: &[[usize; 4]],
        node_count: usize,
        dof_to_free: &[usize],
        free_count: usize,
    ) -> Result<Self, FemError> {
        let entries = tets.len() * ELEMENT_ENTRIES;
        if u32::try_from(entries).is_err() {
            return Err(FemError::TooLarge { entries });
        }

        // Node incidence (counting sort, so each node's list is in tet order).
        let mut node_ptr = vec![0usize; node_count + 1];
        for tet in tets {
            for &i in tet {
                node_ptr[i + 1] += 1;
            }
        }
        for i in 0..node_count {
            node_ptr[i + 1] += node_ptr[i];
        }
        let mut fill = node_ptr.clone();
        let mut node_src = vec![0u32; node_ptr[node_count]];
        for (t, tet) in tets.iter().enumerate() {
            for (a, &i) in tet.iter().enumerate() {
                node_src[fill[i]] = (4 * t + a) as u32;
                fill[i] += 1;
            }
        }

        // Node adjacency: nodes sharing a tet (including the node itself), sorted.
        let adjacency: Vec<Vec<usize>> = (0..node_count)
            .into_par_iter()
            .map(|i| {
                let mut nb: Vec<usize> = node_src[node_ptr[i]..node_ptr[i + 1]]
                    .iter()
                    .flat_map(|&s| tets[s as usize / 4])
                    .collect();
                nb.sort_unstable();
                nb.dedup();
                nb
            })
            .collect();

        // CSC columns in free-index order; rows of free DOF (node i, comp n) are the free DOFs
        // of i's neighbours, which come out sorted because free indices increase with the DOF.
        let mut col_ptr = Vec::with_capacity(free_count + 1);
        col_ptr.push(0usize);
        let mut row_idx = Vec::new();
        let mut free_dof_node = vec![0usize; free_count];
        for (dof, &f) in dof_to_free.iter().enumerate() {
            if f != usize::MAX {
                free_dof_node[f] = dof / 3;
            }
        }
        for &node in &free_dof_node {
            for &nb in &adjacency[node] {
                for m in 0..3 {
                    let r = dof_to_free[3 * nb + m];
                    if r != usize::MAX {
                        row_idx.push(r);
                    }
                }
            }
            col_ptr.push(row_idx.len());
        }
        let nnz = row_idx.len();
        let slot = |r: usize, c: usize| -> usize {
            let rows = &row_idx[col_ptr[c]..col_ptr[c + 1]];
            // The pattern was built from the same adjacency, so the entry exists.
            col_ptr[c]
                + rows
                    .binary_search(&r)
                    .expect("element entry inside the stiffness pattern")
        };
        let diag_slot: Vec<usize> = (0..free_count).map(|f| slot(f, f)).collect();

        // Scatter map element entry → slot, then transposed into the gather lists.
        let scatter: Vec<u32> = tets
            .par_iter()
            .flat_map_iter(|tet| {
                let dofs: [usize; 12] =
                    std::array::from_fn(|l| dof_to_free[3 * tet[l / 3] + l % 3]);
                (0..ELEMENT_ENTRIES).map(move |k| {
                    let (r, c) = (dofs[k / 12], dofs[k % 12]);
                    if r == usize::MAX || c == usize::MAX {
                        u32::MAX
                    } else {
                        // nnz ≤ entries < u32::MAX, checked above.
                        slot(r, c) as u32
                    }
                })
            })
            .collect();
        let mut gather_ptr = vec![0usize; nnz + 1];
        for &s in &scatter {
            if s != u32::MAX {
                gather_ptr[s as usize + 1] += 1;
            }
        }
        for s in 0..nnz {
            gather_ptr[s + 1] += gather_ptr[s];
        }
        let mut fill = gather_ptr.clone();
        let mut gather_src = vec![0u32; gather_ptr[nnz]];
        for (k, &s) in scatter.iter().enumerate() {
            if s != u32::MAX {
                gather_src[fill[s as usize]] = k as u32;
                fill[s as usize] += 1;
            }
        }

        let symbolic =
            SymbolicSparseColMat::new_checked(free_count, free_count, col_ptr, None, row_idx);
        Ok(Self {
            symbolic,
            gather_ptr,
            gather_src,
            diag_slot,
            node_ptr,
            node_src,
        })
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.gather_ptr.len() - 1
    }

    /// values[s] = Σ element entries gathered into slot s.
    pub fn gather_matrix(&self, elem: &[f64], values: &mut [f64]) {
        assert_eq!(values.len(), self.nnz());
        values
            .par_chunks_mut(SLOT_CHUNK)
            .enumerate()
            .for_each(|(chunk, vals)| {
                let base = chunk * SLOT_CHUNK;
                for (k, v) in vals.iter_mut().enumerate() {
                    let s = base + k;
                    *v = self.gather_src[self.gather_ptr[s]..self.gather_ptr[s + 1]]
                        .iter()
                        .map(|&e| elem[e as usize])
                        .sum();
                }
            });
    }

    /// f[3i + m] = Σ over (t, a) incident to node i of elem[12 t + 3 a + m], all DOFs.
    pub fn gather_vector(&self, elem: &[f64], f: &mut [f64]) {
        f.par_chunks_mut(3)
            .enumerate()
            .with_min_len(256)
            .for_each(|(i, fi)| {
                let mut acc = [0.0; 3];
                for &s in &self.node_src[self.node_ptr[i]..self.node_ptr[i + 1]] {
                    let base = 3 * s as usize;
                    acc[0] += elem[base];
                    acc[1] += elem[base + 1];
                    acc[2] += elem[base + 2];
                }
                fi.copy_from_slice(&acc);
            });
    }
}
