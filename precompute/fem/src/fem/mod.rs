//! Linear-tet finite elements: E(u) = Σₑ Wₑ Ψ(Fₑ(u)), f_int = ∂E/∂u, K = ∂²E/∂u², and the
//! lumped mass, paper §3.1 (discretisation as in Sifakis & Barbič, "FEM simulation of 3D
//! deformable solids", SIGGRAPH 2012 course).
//!
//! Layout: DOF `3i + m` is component m of node i's displacement; vectors of length 3N are
//! "full", vectors over the free DOFs only are "free" and ordered by increasing DOF
//! ([`Model::free_dofs`]). Matrices ([`Model::tangent`], [`Model::rest_stiffness`]) are over the
//! free DOFs, CSC, with both triangles stored.
//!
//! Precision: every element quantity is evaluated from the displacement gradient
//! G = Σₐ uₐ gₐᵀ through the materials' `energy_g` / `pk1_g` / `dpdf_g`, never from F − I, so
//! the internal force keeps full relative precision however small the displacement (a stress
//! from F − I has an absolute error ≈ ε·k, a floor no relative tolerance can get under).
//!
//! Parallelism: every element quantity is computed in parallel (rayon) into a per-element
//! buffer, then reduced per node / per matrix slot in a fixed order, so energies, forces and
//! matrices are bit-for-bit identical whatever the thread count.
//!
//! - [`element`]: one tet — Dm⁻¹, shape gradients, F, nodal forces, 12×12 tangent.
//! - [`mass`]: lumped mass.
//! - [`assembly`]: the sparsity pattern computed once, and the gather maps.
//! - [`SparseCholesky`]: numeric Cholesky reusing the model's symbolic analysis and buffers.

mod assembly;
mod cholesky;
pub mod element;
mod mass;
#[cfg(test)]
pub(crate) mod test_support;

use crate::material::Material;
use crate::mesh::TetMesh;
use assembly::Pattern;
pub use cholesky::{NotPositiveDefinite, SparseCholesky};
use element::{ELEMENT_ENTRIES, TetGeometry, project_psd};
use faer::Side;
use faer::sparse::linalg::cholesky::{
    SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMatRef};
use nalgebra::Matrix3;
use rayon::prelude::*;
use std::fmt;
use std::sync::{Mutex, OnceLock};

/// Tets per rayon task for per-element work.
const TET_CHUNK: usize = 128;

/// Why a [`Model`] could not be built.
#[derive(Debug, thiserror::Error)]
pub enum FemError {
    /// ρ ≤ 0 or not finite.
    #[error("density must be positive and finite, got {0}")]
    Density(f64),
    /// The fixed-DOF mask does not have one entry per DOF.
    #[error("fixed-DOF mask has {got} entries, expected 3 × nodes = {expected}")]
    FixedMaskLength {
        /// 3N.
        expected: usize,
        /// The mask's length.
        got: usize,
    },
    /// Every DOF is fixed: there is nothing to solve for.
    #[error("every DOF is fixed; nothing to solve for")]
    NoFreeDof,
    /// A node with free DOFs belongs to no tet: it would have no mass and no stiffness.
    #[error("node {0} belongs to no tet but has free DOFs (remove it or fix it)")]
    IsolatedNode(usize),
    /// A tet's rest edge matrix is not invertible (cannot happen for a validated mesh).
    #[error("tet {0} has a singular rest edge matrix")]
    DegenerateTet(usize),
    /// The material gives a non-finite stiffness at rest.
    #[error("the material's stiffness at rest is not finite")]
    NonFiniteRestStiffness,
    /// The element-entry index would not fit the 32-bit gather maps.
    #[error("mesh too large: {entries} element-matrix entries exceed the 32-bit gather maps")]
    TooLarge {
        /// 144 × tets.
        entries: usize,
    },
}

/// Which element tangent to assemble.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TangentMode {
    /// The exact Hessian ∂²E/∂u².
    Exact,
    /// Per element, ∂P/∂F projected onto the PSD cone ([`element::project_psd`]): a PSD
    /// stand-in for an indefinite Hessian (compressed StVK / Neo-Hookean).
    Projected,
}

/// Per-element scratch buffers for the hot paths, reused between calls so a Newton
/// iteration does not allocate (and page-fault) megabytes each time.
#[derive(Debug, Default)]
pub struct Workspace {
    elem_k: Vec<f64>,
    elem_f: Vec<f64>,
    elem_e: Vec<f64>,
}

/// A mesh, a material, a density and the anchored DOFs, with everything precomputed that
/// does not depend on the displacement.
pub struct Model {
    mesh: TetMesh,
    material: Box<dyn Material>,
    density: f64,
    fixed: Vec<bool>,
    free: Vec<usize>,
    dof_to_free: Vec<usize>,
    geometry: Vec<TetGeometry>,
    lumped_mass: Vec<f64>,
    free_mass: Vec<f64>,
    pattern: Pattern,
    k0: SparseColMat<usize, f64>,
    symbolic_llt: OnceLock<Option<SymbolicCholesky<usize>>>,
    workspaces: Mutex<Vec<Workspace>>,
}

impl fmt::Debug for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The matrices are summarised: printing megabytes of values helps nobody.
        f.debug_struct("Model")
            .field("nodes", &self.mesh.node_count())
            .field("tets", &self.mesh.tet_count())
            .field("material", &self.material)
            .field("density", &self.density)
            .field("free_dofs", &self.free.len())
            .field("stiffness_nnz", &self.pattern.nnz())
            .finish_non_exhaustive()
    }
}

impl Model {
    /// Precompute rest geometry, lumped mass, the free-DOF stiffness pattern and its gather
    /// maps, and the rest stiffness K0.
    ///
    /// `fixed_dofs`: length 3N, `true` = anchored DOF (node i has DOFs 3i, 3i+1, 3i+2).
    ///
    /// # Errors
    /// [`FemError`]: bad density, wrong mask length, no free DOF, a free node in no tet, a
    /// material whose rest stiffness is not finite, or a mesh beyond the 32-bit maps.
    pub fn new(
        mesh: TetMesh,
        material: Box<dyn Material>,
        density: f64,
        fixed_dofs: Vec<bool>,
    ) -> Result<Model, FemError> {
        if !(density.is_finite() && density > 0.0) {
            return Err(FemError::Density(density));
        }
        let n = mesh.node_count();
        if fixed_dofs.len() != 3 * n {
            return Err(FemError::FixedMaskLength {
                expected: 3 * n,
                got: fixed_dofs.len(),
            });
        }
        let free: Vec<usize> = (0..3 * n).filter(|&d| !fixed_dofs[d]).collect();
        if free.is_empty() {
            return Err(FemError::NoFreeDof);
        }
        let mut dof_to_free = vec![usize::MAX; 3 * n];
        for (k, &d) in free.iter().enumerate() {
            dof_to_free[d] = k;
        }
        let mut in_tet = vec![false; n];
        for tet in mesh.tets() {
            for &i in tet {
                in_tet[i] = true;
            }
        }
        if let Some(i) = (0..n).find(|&i| !in_tet[i] && (0..3).any(|m| !fixed_dofs[3 * i + m])) {
            return Err(FemError::IsolatedNode(i));
        }
        let geometry = (0..mesh.tet_count())
            .map(|t| TetGeometry::new(mesh.tet_positions(t)).ok_or(FemError::DegenerateTet(t)))
            .collect::<Result<Vec<_>, _>>()?;
        let lumped_mass = mass::lumped_mass(n, mesh.tets(), &geometry, density);
        let free_mass = free.iter().map(|&d| lumped_mass[d / 3]).collect();
        let pattern = Pattern::new(mesh.tets(), n, &dof_to_free, free.len())?;
        let mut model = Model {
            k0: SparseColMat::new(pattern.symbolic.clone(), vec![0.0; pattern.nnz()]),
            mesh,
            material,
            density,
            fixed: fixed_dofs,
            free,
            dof_to_free,
            geometry,
            lumped_mass,
            free_mass,
            pattern,
            symbolic_llt: OnceLock::new(),
            workspaces: Mutex::new(Vec::new()),
        };
        let zero = vec![0.0; 3 * n];
        let mut values = vec![0.0; model.pattern.nnz()];
        let mut ws = Workspace::default();
        model.tangent_values(&zero, TangentMode::Exact, &mut ws, &mut values);
        model.return_workspace(ws);
        if values.iter().any(|v| !v.is_finite()) {
            return Err(FemError::NonFiniteRestStiffness);
        }
        model.k0 = SparseColMat::new(model.pattern.symbolic.clone(), values);
        Ok(model)
    }

    /// The mesh.
    pub fn mesh(&self) -> &TetMesh {
        &self.mesh
    }

    /// The material.
    pub fn material(&self) -> &dyn Material {
        self.material.as_ref()
    }

    /// Density ρ.
    pub fn density(&self) -> f64 {
        self.density
    }

    /// 3N.
    pub fn dof_count(&self) -> usize {
        self.fixed.len()
    }

    /// Number of free (not anchored) DOFs.
    pub fn free_dof_count(&self) -> usize {
        self.free.len()
    }

    /// The anchored-DOF mask, length 3N.
    pub fn fixed_dofs(&self) -> &[bool] {
        &self.fixed
    }

    /// Free index → full DOF, increasing.
    pub fn free_dofs(&self) -> &[usize] {
        &self.free
    }

    /// ‖v‖ over the free DOFs of a full-length (3N) vector.
    pub fn free_norm(&self, v: &[f64]) -> f64 {
        self.free.iter().map(|&d| v[d] * v[d]).sum::<f64>().sqrt()
    }

    /// Full DOF → free index, `None` for an anchored DOF or one out of range.
    pub fn free_index(&self, dof: usize) -> Option<usize> {
        self.dof_to_free
            .get(dof)
            .copied()
            .filter(|&f| f != usize::MAX)
    }

    /// Per node: ρ · (sum of incident tet volumes) / 4.
    pub fn lumped_mass(&self) -> &[f64] {
        &self.lumped_mass
    }

    /// The lumped mass of each free DOF (the diagonal of M over the free DOFs).
    pub fn free_mass(&self) -> &[f64] {
        &self.free_mass
    }

    /// Rest geometry of every tet.
    pub fn geometry(&self) -> &[TetGeometry] {
        &self.geometry
    }

    /// Copy the free entries of the full vector `full` into `free` (length free count).
    pub fn restrict(&self, full: &[f64], free: &mut [f64]) {
        assert_eq!(full.len(), self.dof_count());
        assert_eq!(free.len(), self.free.len());
        for (x, &d) in free.iter_mut().zip(&self.free) {
            *x = full[d];
        }
    }

    /// Write the free vector `free` into the free entries of `full`; fixed entries untouched.
    pub fn extend(&self, free: &[f64], full: &mut [f64]) {
        assert_eq!(full.len(), self.dof_count());
        assert_eq!(free.len(), self.free.len());
        for (x, &d) in free.iter().zip(&self.free) {
            full[d] = *x;
        }
    }

    /// F of tet `t` under the full displacement `u`.
    pub fn deformation_gradient(&self, t: usize, u: &[f64]) -> Matrix3<f64> {
        self.geometry[t].deformation_gradient(&self.element_displacement(t, u))
    }

    /// G = F − I of tet `t` under the full displacement `u`, computed from `u` (accurate at
    /// any scale; see [`element::TetGeometry::displacement_gradient`]).
    pub fn displacement_gradient(&self, t: usize, u: &[f64]) -> Matrix3<f64> {
        self.geometry[t].displacement_gradient(&self.element_displacement(t, u))
    }

    #[inline]
    fn element_displacement(&self, t: usize, u: &[f64]) -> [[f64; 3]; 4] {
        self.mesh.tets()[t].map(|i| [u[3 * i], u[3 * i + 1], u[3 * i + 2]])
    }

    /// W Ψ(I + G) of one element; NaN (from a non-finite u) counts as undefined, +∞.
    #[inline]
    fn element_energy(&self, t: usize, g: &Matrix3<f64>) -> f64 {
        let e = self.geometry[t].volume * self.material.energy_g(g);
        if e.is_nan() { f64::INFINITY } else { e }
    }

    /// Total elastic energy E(u) = Σₑ Wₑ Ψ(Fₑ); +∞ if any element's energy is undefined.
    /// Summed per fixed chunk of tets, then in order: deterministic.
    pub fn energy(&self, u: &[f64]) -> f64 {
        assert_eq!(u.len(), self.dof_count());
        let partial: Vec<f64> = (0..self.mesh.tet_count())
            .into_par_iter()
            .chunks(TET_CHUNK)
            .map(|ts| {
                ts.into_iter()
                    .map(|t| self.element_energy(t, &self.displacement_gradient(t, u)))
                    .sum::<f64>()
            })
            .collect();
        partial.into_iter().sum()
    }

    /// Internal force f_int = ∂E/∂u, length 3N (anchored DOFs included: there it is the
    /// reaction the anchor must supply).
    pub fn internal_force(&self, u: &[f64], f_int: &mut [f64]) {
        let mut ws = self.take_workspace();
        self.energy_and_force(u, f_int, &mut ws);
        self.return_workspace(ws);
    }

    /// E(u) and f_int(u) in one pass over the elements (shared F). Returns
    /// `(E, Σₑ |Wₑ Ψₑ|)`; the second is the scale of E's round-off, which the line search uses.
    pub fn energy_and_force(&self, u: &[f64], f_int: &mut [f64], ws: &mut Workspace) -> (f64, f64) {
        assert_eq!(u.len(), self.dof_count());
        assert_eq!(f_int.len(), self.dof_count());
        let nt = self.mesh.tet_count();
        ws.elem_f.resize(12 * nt, 0.0);
        ws.elem_e.resize(nt, 0.0);
        ws.elem_f
            .par_chunks_mut(12)
            .zip(ws.elem_e.par_iter_mut())
            .enumerate()
            .with_min_len(TET_CHUNK)
            .for_each(|(t, (fe, ee))| {
                let g = self.displacement_gradient(t, u);
                *ee = self.element_energy(t, &g);
                self.geometry[t].forces(&self.material.pk1_g(&g), fe);
            });
        self.pattern.gather_vector(&ws.elem_f, f_int);
        let energy = ws.elem_e.iter().sum();
        let scale = ws.elem_e.iter().map(|e| e.abs()).sum();
        (energy, scale)
    }

    /// Fill `values` (length [`Model::stiffness_pattern`]`.row_idx().len()`) with the
    /// free-DOF tangent at u, in the pattern's slot order.
    pub fn tangent_values(
        &self,
        u: &[f64],
        mode: TangentMode,
        ws: &mut Workspace,
        values: &mut [f64],
    ) {
        assert_eq!(u.len(), self.dof_count());
        let nt = self.mesh.tet_count();
        ws.elem_k.resize(ELEMENT_ENTRIES * nt, 0.0);
        ws.elem_k
            .par_chunks_mut(ELEMENT_ENTRIES)
            .enumerate()
            .with_min_len(TET_CHUNK / 4)
            .for_each(|(t, ke)| {
                let c = self.material.dpdf_g(&self.displacement_gradient(t, u));
                let c = match mode {
                    TangentMode::Exact => c,
                    TangentMode::Projected => project_psd(&c),
                };
                self.geometry[t].stiffness(&c, ke);
            });
        self.pattern.gather_matrix(&ws.elem_k, values);
    }

    /// The exact free-DOF tangent K(u) = ∂f_int/∂u as a new matrix (allocates; the solvers use
    /// [`Model::tangent_values`] into a reused buffer).
    pub fn tangent(&self, u: &[f64]) -> SparseColMat<usize, f64> {
        self.tangent_with(u, TangentMode::Exact)
    }

    /// The free-DOF tangent in the given mode, as a new matrix.
    pub fn tangent_with(&self, u: &[f64], mode: TangentMode) -> SparseColMat<usize, f64> {
        let mut values = vec![0.0; self.pattern.nnz()];
        let mut ws = self.take_workspace();
        self.tangent_values(u, mode, &mut ws, &mut values);
        self.return_workspace(ws);
        SparseColMat::new(self.pattern.symbolic.clone(), values)
    }

    /// The linear stiffness at rest K0 = K(0) over the free DOFs (Rayleigh damping, modes).
    pub fn rest_stiffness(&self) -> &SparseColMat<usize, f64> {
        &self.k0
    }

    /// The free-DOF stiffness pattern (shared by every tangent and K0).
    pub fn stiffness_pattern(&self) -> SymbolicSparseColMatRef<'_, usize> {
        self.pattern.symbolic.as_ref()
    }

    /// A matrix view of `values` in the stiffness pattern.
    ///
    /// # Panics
    /// If `values` does not have one entry per pattern slot.
    pub fn matrix_view<'a>(&'a self, values: &'a [f64]) -> SparseColMatRef<'a, usize, f64> {
        SparseColMatRef::new(self.pattern.symbolic.as_ref(), values)
    }

    /// Slot of each free DOF's diagonal entry in the pattern's values.
    pub fn diagonal_slots(&self) -> &[usize] {
        &self.pattern.diag_slot
    }

    /// The symbolic Cholesky factorisation of the stiffness pattern (lower triangle, AMD
    /// ordering), computed on first use and shared by every later numeric factorisation
    /// ([`SparseCholesky`]). `None` only if faer failed (out of memory).
    pub fn symbolic_cholesky(&self) -> Option<&SymbolicCholesky<usize>> {
        self.symbolic_llt
            .get_or_init(|| {
                factorize_symbolic_cholesky(
                    self.pattern.symbolic.as_ref(),
                    Side::Lower,
                    SymmetricOrdering::Amd,
                    Default::default(),
                )
                .ok()
            })
            .as_ref()
    }

    /// A workspace for the hot paths: one handed back earlier by
    /// [`Model::return_workspace`] (buffers already sized), or a new one.
    pub fn take_workspace(&self) -> Workspace {
        self.workspaces
            .lock()
            .map(|mut pool| pool.pop())
            .ok()
            .flatten()
            .unwrap_or_default()
    }

    /// Give a workspace back for reuse by later solves on this model.
    pub fn return_workspace(&self, ws: Workspace) {
        if let Ok(mut pool) = self.workspaces.lock() {
            // A few are plenty (one per concurrent solve); drop the rest.
            if pool.len() < 8 {
                pool.push(ws);
            }
        }
    }

    /// y = K0 x over the free DOFs.
    pub fn rest_stiffness_mul(&self, x: &[f64], y: &mut [f64]) {
        symmetric_mul(self.k0.as_ref(), x, y);
    }
}

/// y = A x for a CSC matrix A with both triangles stored.
pub(crate) fn symmetric_mul(a: SparseColMatRef<'_, usize, f64>, x: &[f64], y: &mut [f64]) {
    assert_eq!(x.len(), a.ncols());
    assert_eq!(y.len(), a.nrows());
    let (sym, val) = a.parts();
    let col_ptr = sym.col_ptr();
    let row_idx = sym.row_idx();
    // Row i of a symmetric matrix is column i: a gather per row, parallel and deterministic.
    y.par_iter_mut()
        .enumerate()
        .with_min_len(512)
        .for_each(|(i, yi)| {
            let r = col_ptr[i]..col_ptr[i + 1];
            *yi = row_idx[r.clone()]
                .iter()
                .zip(&val[r])
                .map(|(&j, &v)| v * x[j])
                .sum();
        });
}

#[cfg(test)]
mod tests;
