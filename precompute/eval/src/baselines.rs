//! The two geometric-warp baselines DeepWarp is compared against (paper §3.1 "Geometric
//! warp", eqs. 4 and 5): modal warping (Choi & Ko, "Modal warping: real-time simulation of
//! large rotational deformation and manipulation", IEEE TVCG 2005; paper ref. [11]) and
//! rotation-strain warping (the rotation-strain coordinates of Huang et al. 2011, paper refs.
//! [67], [68]; the stored paper text has no reference list to check the titles). Both take the
//! same linear displacement ũ that DeepWarp starts from (full or r-mode, full-length DOF
//! vectors, 3 per node) and return a warped u; neither knows the material.
//!
//! **Rotation vector.** w is the axial vector of the skew part of the displacement gradient
//! G = ∇ũ: [w]× = (G − Gᵀ)/2, i.e. w = ½ ∇ × ũ (the project's convention, ARCHITECTURE.md step 7,
//! [`deepwarp_learn::features::rotation::axial_vector`]). The paper writes "wᵢ = ∇ × uᵢ"; taken
//! literally that is twice the infinitesimal rotation (a rigid u = θ × x has ∇ × u = 2θ), so
//! exp([∇ × u]×) would rotate by twice the angle. Choi & Ko use the infinitesimal rotation
//! ½ ∇ × u, which is what eq. 5's own definition [w]× = (G − Gᵀ)/2 gives too; both baselines
//! here use it.
//!
//! **Modal warping, eq. 4.** The paper's W_MW = (1/t) ∫₀ᵗ exp((τ/t)[w]×) dτ (node i moves
//! from x̄ᵢ to x̄ᵢ + ũᵢ in time t at constant local velocity, while its frame's angular
//! velocity ramps linearly) is, substituting s = τ/t, independent of t:
//!
//! ```text
//! W_MW(w) = ∫₀¹ exp(s[w]×) ds = I + (1 − cos θ)/θ² [w]× + (θ − sin θ)/θ³ [w]×²,   θ = |w|
//! uᵢ = W_MW(wᵢ) ũᵢ
//! ```
//!
//! (integrate Rodrigues' exp(s[w]×) = I + sin(sθ)/θ [w]× + (1 − cos sθ)/θ² [w]×² term by
//! term). wᵢ is taken per node from the eq. 6 least-squares stencil — the same wᵢ DeepWarp's
//! features and stiffness warping use. Choi & Ko precompute a "modal rotation" matrix Ψ with
//! wᵢ = Ψᵢ q; since wᵢ is linear in ũ, applying the stencil to ũ = Φ q is the same thing
//! for a chosen discrete curl, and works for the full ũ as well. A property worth knowing
//! (tested): for a pure rotation field ũ = [w]× x̄, W_MW [w]× = exp([w]×) − I, so modal
//! warping reproduces the exactly rotated shape.
//!
//! **Rotation-strain warping, eq. 5.** Split G = [w]× + S, S = (G + Gᵀ)/2, treat w as an
//! Euler vector and S as the strain:
//!
//! ```text
//! W_RSW(G) = exp([w]×)(I + S) − I          (the warped displacement gradient)
//! ```
//!
//! The paper gives W per node but not how positions follow from it; as in Huang et al.
//! (rotation-strain coordinates are not integrable in general) the positions are the least
//! squares fit
//!
//! ```text
//! u = argmin Σₑ Vₑ ‖∇u|ₑ − W_RSW(∇ũ|ₑ)‖²_F   subject to uᵢ = ũᵢ on anchored nodes,
//! ```
//!
//! which decouples per component into L u_c = b_c with the P1 Laplacian
//! L_ab = Σₑ Vₑ ∇Nₐ·∇N_b (SPD on the free nodes once every part of the mesh touches an
//! anchor) and bₐ = Σₑ Vₑ Wₑ ∇Nₐ. **W is evaluated per element** from the element's own
//! gradient ∇ũ|ₑ = Σₐ ũₐ ∇Nₐᵀ: for a P1 field that is the exact gradient, it is exactly what
//! the fit compares against, and it needs no averaging (a per-node W from the stencil would
//! have to be spread back to elements, smoothing twice). The per-node wᵢ of modal warping
//! and the per-element wₑ here therefore differ slightly on a curved field; both are exact
//! for linear fields.
//!
//! **Anchored nodes** (any fixed DOF) keep ũ in both baselines: the constraint values are
//! the linear solution's, zero on the fixed DOFs.
//!
//! **Cost.** [`modal_warping`]: one stencil gradient per node (≈ 3·deg multiply-adds) plus a
//! 3×3 product, no allocation. [`RotationStrain::apply`]: per tet one gradient, one
//! Rodrigues exponential and four 3-vector scatters, then one forward/backward substitution
//! with the scalar (N_free × N_free, a third of the stiffness's size) Cholesky factor for all
//! three components at once; no allocation. [`RotationStrain::new`] assembles L and
//! factorizes it once.

use deepwarp_fem::fem::Model;
use deepwarp_fem::fem::element::TetGeometry;
use deepwarp_learn::features::StaticNodeData;
use deepwarp_learn::features::rotation::{
    axial_vector, cross_matrix, displacement_gradient, exp_so3, modal_warp_coefficients,
};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::mat::MatMut;
use faer::sparse::linalg::cholesky::{
    LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Par, Side};
use nalgebra::{Matrix3, Vector3};

/// W_MW(w) = ∫₀¹ exp(s[w]×) ds = I + a [w]× + b [w]×², a = (1 − cos θ)/θ²,
/// b = (θ − sin θ)/θ³ (eq. 4, static form; coefficients and their precision:
/// [`modal_warp_coefficients`]).
pub fn modal_warp_matrix(w: &Vector3<f64>) -> Matrix3<f64> {
    let (a, b) = modal_warp_coefficients(w.norm_squared());
    let k = cross_matrix(w);
    Matrix3::identity() + a * k + b * (k * k)
}

/// Modal warping (eq. 4): uᵢ = W_MW(wᵢ) ũᵢ on every free node, wᵢ = axial(skew Gᵢ) from the
/// eq. 6 stencil of `data`; anchored nodes keep ũᵢ. `u_lin` and `out` are full (3N).
///
/// # Panics
/// If `u_lin` or `out` is not 3 × the node count of `data`.
pub fn modal_warping(data: &StaticNodeData, u_lin: &[f64], out: &mut [f64]) {
    let n = data.node_count();
    assert_eq!(u_lin.len(), 3 * n, "u_lin length");
    assert_eq!(out.len(), 3 * n, "out length");
    for i in 0..n {
        let ui = Vector3::new(u_lin[3 * i], u_lin[3 * i + 1], u_lin[3 * i + 2]);
        let v = if data.anchored[i] {
            ui
        } else {
            let w = axial_vector(&displacement_gradient(&data.stencil, i, u_lin));
            modal_warp_matrix(&w) * ui
        };
        out[3 * i..3 * i + 3].copy_from_slice(v.as_slice());
    }
}

/// W_RSW(G) = exp([w]×)(I + S) − I with [w]× = (G − Gᵀ)/2, S = (G + Gᵀ)/2 (eq. 5): the
/// rotation-strain warped displacement gradient.
pub fn rotation_strain_gradient(g: &Matrix3<f64>) -> Matrix3<f64> {
    let w = axial_vector(g);
    let s = (g + g.transpose()) * 0.5;
    // exp([w]×)(I + S) − I = (R − I) + R S: no I + S rounding for small strains.
    let r = exp_so3(&w);
    (r - Matrix3::identity()) + r * s
}

/// Why [`RotationStrain::new`] failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum BaselineError {
    /// The anchor mask does not have one entry per node.
    #[error("anchor mask has {got} entries, expected {expected}")]
    MaskLength {
        /// Node count.
        expected: usize,
        /// The mask's length.
        got: usize,
    },
    /// No node is anchored: the fit determines u only up to a translation.
    #[error("no anchored node: rotation-strain positions are defined up to a translation")]
    NoAnchor,
    /// A free node no anchor reaches through tets (or a free node in no tet).
    #[error("node {node} is not connected to any anchored node through tets")]
    Unanchored {
        /// The node.
        node: usize,
    },
    /// faer's symbolic analysis, allocation or numeric factorization failed.
    #[error("rotation-strain Laplacian: {0}")]
    Factorization(&'static str),
}

/// The numeric factor of the free-node Laplacian and faer's scratch.
struct Factor {
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    mem: MemBuffer,
}

/// Rotation-strain warping (eq. 5) with the least-squares position reconstruction: the
/// Laplacian is factorized once in [`RotationStrain::new`], [`RotationStrain::apply`] is
/// one element pass and one three-column solve.
pub struct RotationStrain {
    tets: Vec<[usize; 4]>,
    geometry: Vec<TetGeometry>,
    anchored: Vec<bool>,
    /// Node → row of the free system (`usize::MAX` for anchored nodes).
    free_index: Vec<usize>,
    free_nodes: Vec<usize>,
    factor: Option<Factor>,
    /// Right-hand sides, column-major free × 3 (one column per component).
    rhs: Vec<f64>,
}

impl std::fmt::Debug for RotationStrain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RotationStrain")
            .field("tets", &self.tets.len())
            .field("free_nodes", &self.free_nodes.len())
            .field(
                "factor_nnz",
                &self.factor.as_ref().map_or(0, |f| f.l_values.len()),
            )
            .finish_non_exhaustive()
    }
}

impl RotationStrain {
    /// Assemble and factorize L over the free nodes of `model`'s mesh, with `anchored` (one
    /// entry per node) the nodes whose position is prescribed (usually those with a fixed
    /// DOF, [`StaticNodeData::anchored`]). Only the mesh and rest geometry of `model` are
    /// used, not its material or fixed DOFs.
    ///
    /// # Errors
    /// [`BaselineError::MaskLength`], [`BaselineError::NoAnchor`],
    /// [`BaselineError::Unanchored`] (the Laplacian would be singular),
    /// [`BaselineError::Factorization`].
    pub fn new(model: &Model, anchored: &[bool]) -> Result<Self, BaselineError> {
        let mesh = model.mesh();
        let n = mesh.node_count();
        if anchored.len() != n {
            return Err(BaselineError::MaskLength {
                expected: n,
                got: anchored.len(),
            });
        }
        let tets = mesh.tets().to_vec();
        check_anchored(n, &tets, anchored)?;
        let mut free_index = vec![usize::MAX; n];
        let free_nodes: Vec<usize> = (0..n).filter(|&i| !anchored[i]).collect();
        for (k, &i) in free_nodes.iter().enumerate() {
            free_index[i] = k;
        }
        let geometry = model.geometry().to_vec();
        let nf = free_nodes.len();
        let factor = if nf == 0 {
            None
        } else {
            let mut triplets = Vec::with_capacity(16 * tets.len());
            for (tet, geo) in tets.iter().zip(&geometry) {
                for (a, &na) in tet.iter().enumerate() {
                    let ra = free_index[na];
                    if ra == usize::MAX {
                        continue;
                    }
                    for (b, &nb) in tet.iter().enumerate() {
                        let rb = free_index[nb];
                        if rb == usize::MAX {
                            continue;
                        }
                        let v = geo.volume * dot(&geo.grads[a], &geo.grads[b]);
                        triplets.push(Triplet::new(rb, ra, v));
                    }
                }
            }
            let l = SparseColMat::<usize, f64>::try_new_from_triplets(nf, nf, &triplets)
                .map_err(|_| BaselineError::Factorization("assembly failed"))?;
            let symbolic = factorize_symbolic_cholesky(
                l.symbolic(),
                Side::Lower,
                SymmetricOrdering::Amd,
                Default::default(),
            )
            .map_err(|_| BaselineError::Factorization("symbolic analysis failed"))?;
            let par = Par::Seq;
            let req = StackReq::any_of(&[
                symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
                symbolic.solve_in_place_scratch::<f64>(3, par),
            ]);
            let mut mem = MemBuffer::try_new(req)
                .map_err(|_| BaselineError::Factorization("out of memory"))?;
            let mut l_values = vec![0.0; symbolic.len_val()];
            symbolic
                .factorize_numeric_llt(
                    &mut l_values,
                    l.as_ref(),
                    Side::Lower,
                    LltRegularization::default(),
                    par,
                    MemStack::new(&mut mem),
                    Default::default(),
                )
                .map_err(|_| BaselineError::Factorization("not positive definite"))?;
            Some(Factor {
                symbolic,
                l_values,
                mem,
            })
        };
        Ok(Self {
            tets,
            geometry,
            anchored: anchored.to_vec(),
            free_index,
            free_nodes,
            factor,
            rhs: vec![0.0; 3 * nf],
        })
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.anchored.len()
    }

    /// The rotation-strain warped u of the linear `u_lin` (both full, 3N) into `out`:
    /// Wₑ = W_RSW(∇ũ|ₑ) per tet, then the least-squares positions with anchored nodes at
    /// ũ. Allocates nothing.
    ///
    /// # Panics
    /// If `u_lin` or `out` is not 3 × the node count.
    pub fn apply(&mut self, u_lin: &[f64], out: &mut [f64]) {
        let n = self.node_count();
        assert_eq!(u_lin.len(), 3 * n, "u_lin length");
        assert_eq!(out.len(), 3 * n, "out length");
        let nf = self.free_nodes.len();
        self.rhs.fill(0.0);
        for (tet, geo) in self.tets.iter().zip(&self.geometry) {
            let ue = tet.map(|i| [u_lin[3 * i], u_lin[3 * i + 1], u_lin[3 * i + 2]]);
            let w = rotation_strain_gradient(&geo.displacement_gradient(&ue));
            for (a, &na) in tet.iter().enumerate() {
                let ra = self.free_index[na];
                if ra == usize::MAX {
                    continue;
                }
                let ga = Vector3::from(geo.grads[a]);
                // bₐ = Vₑ Wₑ ∇Nₐ, minus the anchored columns of L times their fixed ũ.
                let mut b = w * ga;
                for (c, &nc) in tet.iter().enumerate() {
                    if self.anchored[nc] {
                        b -= dot(&geo.grads[a], &geo.grads[c]) * Vector3::from(ue[c]);
                    }
                }
                for k in 0..3 {
                    self.rhs[k * nf + ra] += geo.volume * b[k];
                }
            }
        }
        if let Some(f) = &mut self.factor {
            LltRef::new(&f.symbolic, &f.l_values).solve_in_place_with_conj(
                Conj::No,
                MatMut::from_column_major_slice_mut(&mut self.rhs, nf, 3),
                Par::Seq,
                MemStack::new(&mut f.mem),
            );
        }
        for i in 0..n {
            let r = self.free_index[i];
            for k in 0..3 {
                out[3 * i + k] = if r == usize::MAX {
                    u_lin[3 * i + k]
                } else {
                    self.rhs[k * nf + r]
                };
            }
        }
    }
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Every free node must share a tet-connected component with an anchor, or L is singular.
fn check_anchored(n: usize, tets: &[[usize; 4]], anchored: &[bool]) -> Result<(), BaselineError> {
    if !anchored.iter().any(|&a| a) {
        return Err(BaselineError::NoAnchor);
    }
    // Union-find over the tets, with path halving.
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for tet in tets {
        let r0 = root(&mut parent, tet[0]);
        for &v in &tet[1..] {
            let r = root(&mut parent, v);
            parent[r] = r0;
        }
    }
    let mut has_anchor = vec![false; n];
    for i in (0..n).filter(|&i| anchored[i]) {
        let r = root(&mut parent, i);
        has_anchor[r] = true;
    }
    match (0..n).find(|&i| !anchored[i] && !has_anchor[root(&mut parent, i)]) {
        Some(node) => Err(BaselineError::Unanchored { node }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests;
