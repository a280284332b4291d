//! A loaded scene and its step: `q̈ + C_r q̇ + Λ q = Φᵀ f`, `ũ = Φ q` (DESIGN.md step 11 a–d).
//!
//! Per step, with the load f_{n+1} at the end of the step (the host's Newmark convention):
//!
//! 1. **Input check**: dt finite and > 0, every load component finite, buffer lengths right.
//!    Nothing is written before this passes.
//! 2. **Modal force** `q_f = Φᵀ f`: a uniform acceleration g costs O(r) through the stored
//!    projection `Σ_a g_a Φᵀ M e_a`; per-node forces f_i on the stored nodes add
//!    `Σ_i Φ_iᵀ f_i`, O(N_s r). With warping, each stencil node's total force `f_i + m_i g` is
//!    un-rotated by R_iᵀ (R_i from the previous step's ũ), entering as the correction
//!    `Φ_iᵀ (R_iᵀ − I)(f_i + m_i g)` on top of the unwarped sum, O(N_s r). A circular field
//!    (feature `circular`, `Circular`) adds its f_i to each stored node's per-node force.
//!    Nodes that are not stored (interior nodes of a surface-only asset) and stored nodes
//!    without a stencil row carry their share of g unrotated, which is exact when every node
//!    is stored.
//! 3. **Modes**: one closed-form Newmark step per mode (closed form in `newmark.rs`, computed in f64), O(r). The new
//!    state is computed and checked (finite, and small enough that `Φ q` cannot overflow)
//!    before it is committed, so a step either fully happens or leaves the state untouched.
//! 4. **Output** `ũ_o = Φ_o q` for the N_o output nodes into the caller's buffer, O(N_o r)
//!    (with warping ũ of every stored node is kept as well, for the next step's R_i).
//!
//! The initial state is rest, q = q̇ = q̈ = 0, which is the Newmark start for a body at rest
//! with no load at t = 0.

use crate::Real;
use crate::asset::{self, LoadError, Section, StorageRequirement};
use crate::kernels::{axpy3, node_displacement};
#[cfg(feature = "circular")]
pub use crate::load::Circular;
use crate::load::node_force;
pub use crate::load::{Load, StepError};
pub use crate::model::Stencil;
use crate::model::validate::{OUTPUT_LIMIT, check_non_negative, validate_stencil};
use crate::newmark::{self, ModeState};

/// A validated scene living in caller-owned storage, ready to step.
///
/// Created by [`Scene::load`]; borrows the two storage slices for `'a` and never allocates.
#[derive(Debug)]
pub struct Scene<'a> {
    modes: usize,
    stored: usize,
    output: usize,
    warping: bool,
    /// max over Φ rows of Σ_j |Φ_row,j|: |ũ component| ≤ row_bound · max_j |q_j|.
    row_bound: Real,
    eigenvalues: &'a [Real],
    damping: &'a [Real],
    mode_rows: &'a [Real],
    projection: &'a [Real],
    masses: &'a [Real],
    rest_positions: &'a [Real],
    node_ids: &'a [u32],
    output_nodes: &'a [u32],
    stencil: Option<Stencil<'a>>,
    q: &'a mut [Real],
    v: &'a mut [Real],
    a: &'a mut [Real],
    /// Modal force scratch, r.
    force: &'a mut [Real],
    /// ũ of every stored node after the last step (warping or network; empty otherwise).
    displacement: &'a mut [Real],
    /// The correction network and its per-node data (assets with [`asset::flags::NET`]).
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    correction: Option<Correction<'a>>,
}

/// A loaded network and the state of its features.
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
#[derive(Debug)]
struct Correction<'a> {
    net: crate::net::Net<'a>,
    st: crate::correction::NetStatic<'a>,
    /// Cached (p, d) per output node for `field`.
    pd: &'a mut [Real],
    /// The field `pd` was computed for (direction 0 before any load).
    field: FieldKey,
}

/// What the cached p, d depend on.
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
#[derive(Clone, Copy, Debug, PartialEq)]
enum FieldKey {
    /// A directional field's unit direction.
    Directional([Real; 3]),
    /// A circular field's unit axis and point.
    #[cfg(feature = "circular")]
    Circular([Real; 3], [Real; 3]),
}

/// The circular field type, or without the `circular` feature an uninhabited stand-in, so
/// that the force loops read the same either way.
/// Splits the first `n` elements off `buf`.
fn take<'a, T>(buf: &mut &'a mut [T], n: usize) -> Result<&'a mut [T], LoadError> {
    let whole = core::mem::take(buf);
    let (head, tail) = whole
        .split_at_mut_checked(n)
        .ok_or(LoadError::StorageTooSmall)?;
    *buf = tail;
    Ok(head)
}

impl<'a> Scene<'a> {
    /// Validates `bytes` completely and copies the asset into `reals` and `indices` (at least
    /// [`asset::required_storage`] words each; any excess is left untouched). The scene starts
    /// at rest.
    ///
    /// # Errors
    /// Any [`LoadError`]; see [`crate::asset`] for the full list of checks. On error the
    /// storage contents are unspecified.
    ///
    /// An asset with a network whose weights are i16 or i8 needs storage of those types too:
    /// use [`Scene::load_with_net`] (this is `load_with_net` with both empty).
    pub fn load(
        bytes: &[u8],
        reals: &'a mut [Real],
        indices: &'a mut [u32],
    ) -> Result<Self, LoadError> {
        Self::load_with_net(bytes, reals, indices, &mut [], &mut [])
    }

    /// As [`Scene::load`], with storage for an embedded network's integer weights: `i16s`
    /// and `i8s` at least [`StorageRequirement::i16s`] and [`StorageRequirement::i8s`] long
    /// (empty slices for assets without a network or with an f32 one).
    ///
    /// With a network ([`asset::flags::NET`]), [`Scene::step`] writes the corrected
    /// u = ũ + δu; [`Scene::step_linear`] writes ũ alone.
    ///
    /// # Errors
    /// As [`Scene::load`], plus [`LoadError::BadNetwork`] for an embedded network that
    /// `crate::net` rejects or a network section with a non-positive radius or values the
    /// correction could overflow with, [`LoadError::BadStencil`] if an output node has no
    /// stencil row, and [`LoadError::FeatureDisabled`] for a weight kind compiled out.
    pub fn load_with_net(
        bytes: &[u8],
        reals: &'a mut [Real],
        indices: &'a mut [u32],
        i16s: &'a mut [i16],
        i8s: &'a mut [i8],
    ) -> Result<Self, LoadError> {
        let (_, layout, arrays) = asset::parse(bytes)?;
        let need: StorageRequirement = layout.storage().ok_or(LoadError::BadCounts)?;
        if reals.len() < need.reals
            || indices.len() < need.indices
            || i16s.len() < need.i16s
            || i8s.len() < need.i8s
        {
            return Err(LoadError::StorageTooSmall);
        }
        let [n_lam, n_damp, n_phi, n_proj, n_mass, n_rest, n_w] =
            layout.float_sections().ok_or(LoadError::BadCounts)?;
        let [n_ids, n_out, n_off, n_nb] = layout.index_sections().ok_or(LoadError::BadCounts)?;
        let (r, n) = (layout.modes, layout.stored);

        let mut reals = reals;
        let mut indices = indices;
        let mut rd = asset::Reader::new(arrays);

        let eigenvalues = take(&mut reals, n_lam)?;
        rd.reals(eigenvalues, Section::Eigenvalues)?;
        check_non_negative(eigenvalues, Section::Eigenvalues)?;
        let damping = take(&mut reals, n_damp)?;
        rd.reals(damping, Section::Damping)?;
        check_non_negative(damping, Section::Damping)?;
        let mode_rows = take(&mut reals, n_phi)?;
        rd.reals(mode_rows, Section::ModeRows)?;
        let mut row_bound: Real = 0.0;
        for row in mode_rows.chunks_exact(r) {
            row_bound = row_bound.max(row.iter().map(|x| x.abs()).sum());
        }
        // A row whose absolute sum overflows could make Φ q overflow for a finite q.
        if !row_bound.is_finite() {
            return Err(LoadError::NonFinite(Section::ModeRows));
        }
        let projection = take(&mut reals, n_proj)?;
        rd.reals(projection, Section::UniformProjection)?;
        let masses = take(&mut reals, n_mass)?;
        rd.reals(masses, Section::Masses)?;
        check_non_negative(masses, Section::Masses)?;
        let rest_positions = take(&mut reals, n_rest)?;
        rd.reals(rest_positions, Section::RestPositions)?;
        let weights = take(&mut reals, n_w)?;
        rd.reals(weights, Section::StencilWeights)?;

        let node_ids = take(&mut indices, n_ids)?;
        rd.indices(node_ids, None, Section::NodeIds)?;
        let output_nodes = take(&mut indices, n_out)?;
        rd.indices(output_nodes, Some(n), Section::OutputNodes)?;
        let offsets = take(&mut indices, n_off)?;
        rd.indices(offsets, None, Section::StencilOffsets)?;
        let neighbours = take(&mut indices, n_nb)?;
        rd.indices(neighbours, Some(n), Section::StencilNeighbours)?;
        let net_static = take(&mut reals, layout.net_floats().ok_or(LoadError::BadCounts)?)?;
        rd.reals(net_static, Section::NetStatic)?;
        let network = rd.bytes(layout.net_bytes)?;
        if !rd.is_empty() {
            return Err(LoadError::TrailingBytes);
        }

        let stencil = if layout.has_stencil {
            validate_stencil(offsets, neighbours, layout.entries)?;
            Some(Stencil {
                offsets,
                neighbours,
                weights,
            })
        } else {
            None
        };

        let q = take(&mut reals, r)?;
        let v = take(&mut reals, r)?;
        let a = take(&mut reals, r)?;
        let force = take(&mut reals, r)?;
        let keep_u = layout.warping || layout.net;
        let displacement = take(&mut reals, if keep_u { 3 * n } else { 0 })?;
        #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
        let correction = if layout.net {
            let [net_reals, _, _] = layout.net_storage;
            let pd = take(&mut reals, 2 * layout.output)?;
            let nreals = take(&mut reals, net_reals)?;
            Some(load_correction(
                net_static,
                network,
                output_nodes,
                stencil,
                pd,
                nreals,
                i16s,
                i8s,
            )?)
        } else {
            None
        };
        #[cfg(not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")))]
        {
            // Layout::from_header already refused NET without a net feature.
            let _ = (net_static, network, i16s, i8s);
        }
        let mut scene = Scene {
            modes: r,
            stored: n,
            output: layout.output,
            warping: layout.warping,
            row_bound,
            eigenvalues,
            damping,
            mode_rows,
            projection,
            masses,
            rest_positions,
            node_ids,
            output_nodes,
            stencil,
            q,
            v,
            a,
            force,
            displacement,
            #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
            correction,
        };
        scene.reset();
        Ok(scene)
    }

    /// Back to rest: q = q̇ = q̈ = 0 (and ũ = 0, so every R_i = I).
    pub fn reset(&mut self) {
        self.q.fill(0.0);
        self.v.fill(0.0);
        self.a.fill(0.0);
        self.force.fill(0.0);
        self.displacement.fill(0.0);
        #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
        if let Some(c) = &mut self.correction {
            c.field = FieldKey::Directional([0.0; 3]);
            crate::correction::potential_digression(&c.st, self.output_nodes, [0.0; 3], c.pd);
        }
    }

    /// Advances one step of size `dt` (seconds) under `load` (at the end of the step) and writes
    /// the displacement of the output nodes into `out` (3 per output node, in output order):
    /// ũ, or with a network in the asset the corrected u = ũ + δu (see `crate::correction`;
    /// [`Scene::step_linear`] skips the correction). The network's load direction is the
    /// uniform field's, or with per-node forces that of the total force `Σ f_i + g Σ m_i`
    /// over the stored nodes; a zero load keeps the previous direction. A load with a circular
    /// field of nonzero magnitude (feature `circular`) uses the circular features instead.
    ///
    /// The correction adds O(N_o) network evaluations, and O(N_s) when the load direction
    /// changes.
    ///
    /// Cost: O(r) for a uniform field alone without warping, plus O(N_s r) for per-node forces
    /// or warping, plus O(N_o r) for the output — fixed by the asset, never data-dependent.
    ///
    /// # Errors
    /// [`StepError`] for a bad dt, a non-finite load, wrong buffer lengths or an overflowing
    /// result. On error the state is unchanged and `out` is left as it was, except after
    /// [`StepError::Overflow`], where `out` may hold partial values.
    pub fn step(&mut self, dt: Real, load: Load<'_>, out: &mut [Real]) -> Result<(), StepError> {
        self.step_impl(dt, load, out, true)
    }

    /// As [`Scene::step`], but writes the linear ũ even when the asset has a network.
    ///
    /// # Errors
    /// As [`Scene::step`].
    pub fn step_linear(
        &mut self,
        dt: Real,
        load: Load<'_>,
        out: &mut [Real],
    ) -> Result<(), StepError> {
        self.step_impl(dt, load, out, false)
    }

    fn step_impl(
        &mut self,
        dt: Real,
        load: Load<'_>,
        out: &mut [Real],
        correct: bool,
    ) -> Result<(), StepError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(StepError::BadTimeStep);
        }
        let g = load.acceleration;
        if !g.iter().all(|x| x.is_finite()) {
            return Err(StepError::NonFiniteLoad);
        }
        if let Some(f) = load.forces {
            if f.len() != 3 * self.stored {
                return Err(StepError::ForceLength);
            }
            if !f.iter().all(|x| x.is_finite()) {
                return Err(StepError::NonFiniteLoad);
            }
        }
        if out.len() != 3 * self.output {
            return Err(StepError::OutputLength);
        }

        self.project(&load);
        if !self.force.iter().all(|x| x.is_finite()) {
            return Err(StepError::Overflow);
        }

        // Trial pass: the new state must be finite and keep Φ q finite; nothing is written.
        let mut q_max: Real = 0.0;
        for j in 0..self.modes {
            let s = self.trial(j, dt);
            if !(s.q.is_finite() && s.v.is_finite() && s.a.is_finite()) {
                return Err(StepError::Overflow);
            }
            q_max = q_max.max(s.q.abs());
        }
        if q_max * self.row_bound > OUTPUT_LIMIT {
            return Err(StepError::Overflow);
        }
        // Commit: the same pure function, so the same numbers.
        for j in 0..self.modes {
            let s = self.trial(j, dt);
            if let (Some(q), Some(v), Some(a)) =
                (self.q.get_mut(j), self.v.get_mut(j), self.a.get_mut(j))
            {
                (*q, *v, *a) = (s.q, s.v, s.a);
            }
        }
        self.write_output(out);
        #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
        if correct {
            self.correct(load, out);
        }
        #[cfg(not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")))]
        let _ = correct;
        Ok(())
    }

    /// Overwrites `out` with u = ũ + δu when the scene has a network.
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    fn correct(&mut self, load: Load<'_>, out: &mut [Real]) {
        use crate::correction::{correct_node, potential_digression, unit_direction};
        let Some(c) = &mut self.correction else {
            return;
        };
        let Some(st) = self.stencil else {
            return;
        };
        #[cfg(feature = "circular")]
        let circular = load.circular.filter(|cf| cf.magnitude() != 0.0);
        #[cfg(not(feature = "circular"))]
        let circular: Option<crate::load::CircularField> = None;
        match circular {
            #[cfg(feature = "circular")]
            Some(cf) => {
                let key = FieldKey::Circular(cf.axis(), cf.point());
                if key != c.field {
                    c.field = key;
                    crate::correction::circular_potential(
                        &c.st,
                        self.output_nodes,
                        cf.axis(),
                        cf.point(),
                        c.pd,
                    );
                }
            }
            #[cfg(not(feature = "circular"))]
            Some(cf) => match cf {},
            None => {
                let g = load.acceleration;
                let total = match load.forces {
                    None => g,
                    Some(f) => {
                        let mut t = [0.0; 3];
                        for (fi, &m) in f.chunks_exact(3).zip(self.masses) {
                            for a in 0..3 {
                                t[a] += fi[a] + m * g[a];
                            }
                        }
                        t
                    }
                };
                if let Some(e) = unit_direction(total) {
                    let key = FieldKey::Directional(e);
                    if key != c.field {
                        c.field = key;
                        potential_digression(&c.st, self.output_nodes, e, c.pd);
                    }
                }
            }
        }
        for ((o, &k), pd) in out
            .chunks_exact_mut(3)
            .zip(self.output_nodes)
            .zip(c.pd.chunks_exact(2))
        {
            let k = k as usize;
            let (Some(&lo), Some(&hi)) = (st.offsets.get(k), st.offsets.get(k + 1)) else {
                continue;
            };
            let (lo, hi) = (lo as usize, hi as usize);
            let nb = st.neighbours.get(lo..hi).unwrap_or(&[]);
            let wt = st.weights.get(3 * lo..3 * hi).unwrap_or(&[]);
            if let Some(u) = correct_node(&c.net, &c.st, k, nb, wt, self.displacement, pd[0], pd[1])
            {
                o.copy_from_slice(&u);
            }
        }
    }

    /// Mode j's state after one step, from the current state and modal force. Indices are
    /// < r, which load sized every modal array to.
    fn trial(&self, j: usize, dt: Real) -> ModeState {
        let get = |s: &[Real]| s.get(j).copied().unwrap_or(0.0);
        let s0 = ModeState {
            q: get(self.q),
            v: get(self.v),
            a: get(self.a),
        };
        newmark::step(
            s0,
            get(self.eigenvalues),
            get(self.damping),
            get(self.force),
            dt,
        )
    }

    /// `self.force = Φᵀ f` for the load (see the module docs for the warping form).
    fn project(&mut self, load: &Load<'_>) {
        let (g, forces, circular) = (load.acceleration, load.forces, load.circular_field());
        let r = self.modes;
        let (p0, rest) = self.projection.split_at(r.min(self.projection.len()));
        let (p1, p2) = rest.split_at(r.min(rest.len()));
        for (((f, &a), &b), &c) in self.force.iter_mut().zip(p0).zip(p1).zip(p2) {
            *f = a * g[0] + b * g[1] + c * g[2];
        }
        #[cfg(feature = "warping")]
        if self.warping {
            self.project_warped(g, forces, circular);
            return;
        }
        if forces.is_none() && circular.is_none() {
            return;
        }
        let nodes = self
            .mode_rows
            .chunks_exact(3 * r)
            .zip(self.masses)
            .zip(self.rest_positions.chunks_exact(3));
        for (i, ((rows, &m), x)) in nodes.enumerate() {
            let fi = node_force(forces, circular, i, x, m);
            let (x0, rest) = rows.split_at(r);
            let (x1, x2) = rest.split_at(r);
            axpy3(self.force, x0, x1, x2, fi);
        }
    }

    #[cfg(feature = "warping")]
    fn project_warped(
        &mut self,
        g: [Real; 3],
        forces: Option<&[Real]>,
        circular: Option<&crate::load::CircularField>,
    ) {
        use crate::warping::{axial_vector, rodrigues, unrotate_delta};
        let Some(st) = self.stencil else {
            return;
        };
        let r = self.modes;
        let rows = self.mode_rows.chunks_exact(3 * r);
        let starts = st.offsets.iter().zip(st.offsets.iter().skip(1));
        let rests = self.rest_positions.chunks_exact(3);
        let per_node = forces.is_some() || circular.is_some();
        for (i, (((rows, &m), (&lo, &hi)), x)) in rows
            .zip(self.masses.iter())
            .zip(starts)
            .zip(rests)
            .enumerate()
        {
            let fi = node_force(forces, circular, i, x, m);
            let (lo, hi) = (lo as usize, hi as usize);
            let mut total = fi;
            if hi > lo {
                let nb = st.neighbours.get(lo..hi).unwrap_or(&[]);
                let wt = st.weights.get(3 * lo..3 * hi).unwrap_or(&[]);
                let w = axial_vector(i, nb, wt, self.displacement);
                let body = [fi[0] + m * g[0], fi[1] + m * g[1], fi[2] + m * g[2]];
                let d = unrotate_delta(w, rodrigues(w), body);
                total = [fi[0] + d[0], fi[1] + d[1], fi[2] + d[2]];
            }
            if per_node || total != [0.0; 3] {
                let (x0, rest) = rows.split_at(r);
                let (x1, x2) = rest.split_at(r);
                axpy3(self.force, x0, x1, x2, total);
            }
        }
    }

    /// ũ = Φ q into `out` (and, with warping, into the stored-node displacement).
    fn write_output(&mut self, out: &mut [Real]) {
        let r = self.modes;
        if !self.displacement.is_empty() {
            for (u, rows) in self
                .displacement
                .chunks_exact_mut(3)
                .zip(self.mode_rows.chunks_exact(3 * r))
            {
                u.copy_from_slice(&node_displacement(rows, self.q));
            }
            for (o, &k) in out.chunks_exact_mut(3).zip(self.output_nodes) {
                let k = k as usize;
                if let Some(u) = self.displacement.get(3 * k..3 * k + 3) {
                    o.copy_from_slice(u);
                }
            }
        } else {
            for (o, &k) in out.chunks_exact_mut(3).zip(self.output_nodes) {
                let k = k as usize;
                if let Some(rows) = self.mode_rows.get(3 * r * k..3 * r * (k + 1)) {
                    o.copy_from_slice(&node_displacement(rows, self.q));
                }
            }
        }
    }

    /// Replaces the modal state (e.g. to resume a saved simulation). With warping, ũ of the
    /// stored nodes is recomputed from the new q so the next step's rotations follow it.
    ///
    /// # Errors
    /// [`StepError::StateLength`] unless each slice is r long, [`StepError::NonFiniteLoad`] for
    /// a non-finite value, [`StepError::Overflow`] if `Φ q` could overflow. The state is
    /// unchanged on error.
    pub fn set_state(&mut self, q: &[Real], v: &[Real], a: &[Real]) -> Result<(), StepError> {
        let r = self.modes;
        if q.len() != r || v.len() != r || a.len() != r {
            return Err(StepError::StateLength);
        }
        if !q.iter().chain(v).chain(a).all(|x| x.is_finite()) {
            return Err(StepError::NonFiniteLoad);
        }
        let q_max = q.iter().fold(0.0 as Real, |m, x| m.max(x.abs()));
        if q_max * self.row_bound > OUTPUT_LIMIT {
            return Err(StepError::Overflow);
        }
        self.q.copy_from_slice(q);
        self.v.copy_from_slice(v);
        self.a.copy_from_slice(a);
        if !self.displacement.is_empty() {
            let r = self.modes;
            for (u, rows) in self
                .displacement
                .chunks_exact_mut(3)
                .zip(self.mode_rows.chunks_exact(3 * r))
            {
                u.copy_from_slice(&node_displacement(rows, self.q));
            }
        }
        Ok(())
    }

    /// r, the number of modes.
    pub fn mode_count(&self) -> usize {
        self.modes
    }

    /// N_s, the number of stored nodes (the length of a per-node force slice is 3 N_s).
    pub fn stored_node_count(&self) -> usize {
        self.stored
    }

    /// N_o, the number of output nodes (the length of the output buffer is 3 N_o).
    pub fn output_node_count(&self) -> usize {
        self.output
    }

    /// Whether this scene applies stiffness warping.
    pub fn uses_warping(&self) -> bool {
        self.warping
    }

    /// Whether this scene carries a correction network ([`Scene::step`] then writes the
    /// corrected u).
    pub fn has_net(&self) -> bool {
        #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
        {
            self.correction.is_some()
        }
        #[cfg(not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")))]
        {
            false
        }
    }

    /// ũ of every stored node after the last step (3 each), kept with warping or a network;
    /// empty otherwise.
    pub fn linear_displacements(&self) -> &[Real] {
        self.displacement
    }

    /// The embedded correction network, if any.
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    pub fn net(&self) -> Option<&crate::net::Net<'a>> {
        self.correction.as_ref().map(|c| &c.net)
    }

    /// Chooses the correction network's hidden-layer tanh (see [`crate::net::Tanh`]; the fast
    /// one after load). Returns whether the scene has a network.
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    pub fn set_net_tanh(&mut self, tanh: crate::net::Tanh) -> bool {
        match &mut self.correction {
            Some(c) => {
                c.net.set_tanh(tanh);
                true
            }
            None => false,
        }
    }

    /// The seven network inputs `[|ũ|, |w|, ∠(ũ, w), g, p, d, ν]` of output node `output`
    /// for the current ũ and the cached load direction (as the last [`Scene::step`] used
    /// them, before the guard's clamp). `None` without a network, for an index out of range
    /// or a non-finite feature.
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    pub fn correction_features(&self, output: usize) -> Option<[Real; crate::net::INPUTS]> {
        let c = self.correction.as_ref()?;
        let st = self.stencil?;
        let k = *self.output_nodes.get(output)? as usize;
        let lo = *st.offsets.get(k)? as usize;
        let hi = *st.offsets.get(k + 1)? as usize;
        let pd = c.pd.get(2 * output..2 * output + 2)?;
        crate::correction::node_features(
            &c.st,
            k,
            st.neighbours.get(lo..hi)?,
            st.weights.get(3 * lo..3 * hi)?,
            self.displacement,
            pd[0],
            pd[1],
        )
        .map(|(f, _)| f)
    }

    /// Modal displacements q (r).
    pub fn q(&self) -> &[Real] {
        self.q
    }

    /// Modal velocities q̇ (r).
    pub fn velocities(&self) -> &[Real] {
        self.v
    }

    /// Modal accelerations q̈ (r).
    pub fn accelerations(&self) -> &[Real] {
        self.a
    }

    /// Modal energy `½ q̇ᵀq̇ + ½ qᵀΛq` — the physical kinetic plus strain energy ½ u̇ᵀMu̇ +
    /// ½ uᵀKu when Φ is mass-orthonormal.
    pub fn modal_energy(&self) -> Real {
        let mut e = 0.0;
        for ((&q, &v), &l) in self.q.iter().zip(self.v.iter()).zip(self.eigenvalues) {
            e += 0.5 * v * v + 0.5 * l * q * q;
        }
        e
    }

    /// λ_j per mode.
    pub fn eigenvalues(&self) -> &[Real] {
        self.eigenvalues
    }

    /// c_j per mode.
    pub fn damping(&self) -> &[Real] {
        self.damping
    }

    /// Φ rows of the stored nodes: DOF (i, a) at `(3 i + a) r`.
    pub fn mode_rows(&self) -> &[Real] {
        self.mode_rows
    }

    /// Φᵀ M e_a, axis a at `a r`.
    pub fn uniform_projection(&self) -> &[Real] {
        self.projection
    }

    /// Lumped mass per stored node.
    pub fn masses(&self) -> &[Real] {
        self.masses
    }

    /// Rest position per stored node (3 each).
    pub fn rest_positions(&self) -> &[Real] {
        self.rest_positions
    }

    /// Mesh node id per stored node.
    pub fn node_ids(&self) -> &[u32] {
        self.node_ids
    }

    /// Stored-node index of each output node.
    pub fn output_nodes(&self) -> &[u32] {
        self.output_nodes
    }

    /// The gradient stencil, if the asset has one.
    pub fn stencil(&self) -> Option<Stencil<'_>> {
        self.stencil
    }

    /// R_i = exp(\[w_i\]×) of stored node `node` from the current ũ (the rotation the next
    /// step un-rotates its force by); identity for a node without a stencil row. `None` if the
    /// node is out of range or the scene has no warping.
    #[cfg(feature = "warping")]
    pub fn node_rotation(&self, node: usize) -> Option<[[Real; 3]; 3]> {
        if !self.warping || node >= self.stored {
            return None;
        }
        let st = self.stencil?;
        let lo = *st.offsets.get(node)? as usize;
        let hi = *st.offsets.get(node + 1)? as usize;
        let w = crate::warping::axial_vector(
            node,
            st.neighbours.get(lo..hi)?,
            st.weights.get(3 * lo..3 * hi)?,
            self.displacement,
        );
        Some(crate::warping::rotation_matrix(w))
    }
}

/// Splits the network section's static floats, checks them and loads the embedded network.
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
#[allow(clippy::too_many_arguments)]
fn load_correction<'a>(
    net_static: &'a [Real],
    network: &[u8],
    output_nodes: &[u32],
    stencil: Option<Stencil<'_>>,
    pd: &'a mut [Real],
    reals: &'a mut [Real],
    i16s: &'a mut [i16],
    i8s: &'a mut [i8],
) -> Result<Correction<'a>, LoadError> {
    use crate::asset::NET_SCALARS;
    let st = stencil.ok_or(LoadError::BadCounts)?;
    // Every output node needs its own stencil row: w_i is a network input.
    for &k in output_nodes {
        let k = k as usize;
        match (st.offsets.get(k), st.offsets.get(k + 1)) {
            (Some(lo), Some(hi)) if hi > lo => {}
            _ => return Err(LoadError::BadStencil),
        }
    }
    let (scalars, per_node) = net_static
        .split_at_checked(NET_SCALARS)
        .ok_or(LoadError::Truncated)?;
    let n = per_node.len() / crate::asset::NET_FLOATS_PER_NODE;
    let (rest_unit, rest) = per_node.split_at(3 * n);
    let (geodesic, nearest) = rest.split_at(n);
    let radius = scalars[3];
    let net = crate::net::Net::load(network, reals, i16s, i8s).map_err(asset::error_from_net)?;
    // ρ B bounds |δu|; with |ũ| ≤ f32::MAX / 2 the sum ũ + δu then stays finite.
    if !(radius > 0.0 && radius * net.correction_bound() <= Real::MAX * 0.25) {
        return Err(LoadError::BadNetwork);
    }
    let st = crate::correction::NetStatic {
        center: [scalars[0], scalars[1], scalars[2]],
        radius,
        centroid: [scalars[4], scalars[5], scalars[6]],
        poisson: scalars[7],
        rest_unit,
        geodesic,
        nearest,
    };
    Ok(Correction {
        net,
        st,
        pd,
        field: FieldKey::Directional([0.0; 3]),
    })
}
