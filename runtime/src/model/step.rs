//! The step of a [`Model`] on a [`State`]: `q̈ + C_r q̇ + Λ q = Φᵀ f`, `ũ = Φ q`, u = ũ + δu.
//!
//! Per step, with the load f_{n+1} at the end of the step (the host's Newmark convention):
//!
//! 1. **Input check**: the state is this model's, dt finite and > 0, every load component
//!    finite, buffer lengths right. Nothing is written before this passes.
//! 2. **Pass 1 over Φ — modal force** `q_f = Φᵀ f`: a uniform acceleration g costs O(r)
//!    through the stored projection `Σ_a g_a Φᵀ M e_a`; per-node forces (and a circular
//!    field) add `Σ_i Φ_iᵀ f_i`. With warping the rotation is fused into the same pass: each
//!    stencil node's w_i is computed once from the previous step's ũ and its total force
//!    `f_i + m_i g` un-rotated by R_iᵀ, entering as `Φ_iᵀ (R_iᵀ − I)(f_i + m_i g)` on top of
//!    the unwarped sum. O(N_s r).
//! 3. **Modes**: one closed-form Newmark update per mode (`crate::newmark`, in f64), computed
//!    once into the state's scratch and checked (finite, and small enough that `Φ q` cannot
//!    overflow); only if every mode passes is it copied into q, q̇, q̈, so a step either fully
//!    happens or leaves the state untouched. With a deformation damping each c_j follows the
//!    step's starting q, and with a period correction each mode has the modal mass μ_j of the
//!    step's force (q̇, q̈ carried over from the last step's μ first), and with a whirl
//!    correction the whirl plane's modes the stiffness of their turning rate and the radial
//!    share of the deformation damping's extra term. O(r).
//! 4. **Pass 2 over Φ — reconstruction** `ũ = Φ q`: every stored node with warping or a
//!    network (kept for the next step's rotations and this step's correction), else only the
//!    output nodes, written into `out`. O(N_s r) or O(N_o r).
//! 5. **Correction** (network, [`Model::step`] only): per output node w_k, the features, the
//!    network and u = ũ + δu (`crate::correction`), w_k computed once per node. O(N_o).
//!
//! Two passes over Φ is the least the maths allows: the force must be summed over every node
//! before any mode can advance, and ũ needs the advanced q.
//!
//! Each pass matches once on the asset's Φ precision ([`PhiRows`]) and runs a loop
//! monomorphised for it; `i16` rows' per-mode scales S stay out of the loops: Φᵀ f = S (Φ̂ᵀ f),
//! the r-vector scaled once after the projection (summed in the scratch), and Φ q = Φ̂ (S q),
//! q scaled once into the scratch before the reconstruction.

#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
use super::state::FieldKey;
use super::validate::OUTPUT_LIMIT;
use super::{Model, PhiRows, State};
use crate::Real;
use crate::kernels::{Row, axpy3, node_displacement};
use crate::law;
use crate::load::{Load, StepError, node_force};
use crate::newmark::{self, ModeState};
use core::ops::Range;

/// Words of the batched correction's lanes: 8 lanes × (ũ 3, w 3, g and h 2, p and d 2, δu 3).
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
const BATCH_LANE_WORDS: usize = 8 * 13;

/// The largest ρ² the modal law's terms use ([`Model::deformation_damping`]): far past any
/// pose a network was trained on, and small enough that g_j ρ² stays finite in `f64`.
pub const DEFORMATION_RHO2_MAX: f64 = crate::law::RHO2_MAX;

impl<'a> Model<'a> {
    /// Advances `state` one step of size `dt` (seconds) under `load` (at the end of the step)
    /// and writes the displacement of the output nodes into `out` ([`Model::output_len`]: 3
    /// per output node, in output order): ũ, or with a network the corrected u = ũ + δu
    /// ([`Model::step_linear`] skips the correction). The network's load direction is the
    /// uniform field's, or with per-node forces that of the total force `Σ f_i + g Σ m_i`
    /// over the stored nodes; a zero load keeps the previous direction. A load with a circular
    /// field of nonzero magnitude (feature `circular`) uses the circular features instead.
    ///
    /// It is the stages in order: [`Model::project`], [`Model::integrate`],
    /// [`Model::reconstruct`] over every stored node, and [`Model::reconstruct_correct`] over
    /// every output node (module doc).
    ///
    /// Cost: O(r) for a uniform field alone without warping, plus O(N_s r) for per-node forces
    /// or warping, plus O(N_o r) for the output (O(N_s r) with warping or a network), plus
    /// O(N_o) network evaluations — fixed by the asset, never data-dependent.
    ///
    /// # Errors
    /// [`StepError::WrongModel`] for a state of another model, a bad
    /// dt, a non-finite load, wrong buffer lengths or an overflowing result. On error the
    /// state is unchanged and `out` is left as it was.
    pub fn step(
        &self,
        state: &mut State<'_>,
        dt: Real,
        load: Load<'_>,
        out: &mut [Real],
    ) -> Result<(), StepError> {
        self.advance(state, dt, load, out, true)
    }

    /// As [`Model::step`], but writes the linear ũ even when the model has a network (the
    /// linear-modal and warped-linear methods of the evaluation).
    ///
    /// # Errors
    /// As [`Model::step`].
    pub fn step_linear(
        &self,
        state: &mut State<'_>,
        dt: Real,
        load: Load<'_>,
        out: &mut [Real],
    ) -> Result<(), StepError> {
        self.advance(state, dt, load, out, false)
    }

    fn advance(
        &self,
        s: &mut State<'_>,
        dt: Real,
        load: Load<'_>,
        out: &mut [Real],
        correct: bool,
    ) -> Result<(), StepError> {
        self.check_step(s, dt, &load)?;
        if out.len() != 3 * self.output {
            return Err(StepError::OutputLength);
        }
        let r = self.modes;
        // The modal force lives in the state's scratch between the first two stages; the
        // staged update then takes those words (q over the spent force).
        {
            let (force, _) = s.scratch.split_at_mut(r.min(s.scratch.len()));
            self.project_sum(&load, s.u, force);
        }
        self.integrate_staged(s, dt, None)?;
        #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
        if correct {
            self.update_field(s, &load);
        }
        self.reconstruct_all_stored(s);
        self.reconstruct_range(s, 0..self.output, out, correct);
        Ok(())
    }

    /// The checks every step makes before it writes anything: the state is this model's, dt
    /// finite and > 0, the load finite and of the right length.
    fn check_step(&self, s: &State<'_>, dt: Real, load: &Load<'_>) -> Result<(), StepError> {
        if !s.belongs_to(self) {
            return Err(StepError::WrongModel);
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(StepError::BadTimeStep);
        }
        self.check_load(load)
    }

    fn check_load(&self, load: &Load<'_>) -> Result<(), StepError> {
        if !load.acceleration.iter().all(|x| x.is_finite()) {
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
        Ok(())
    }

    /// **Stage 1, projection**: the load to the modal force `force = Φᵀ f` (r words), with
    /// the warping rotations from the state's ũ of the last step when the model warps; with
    /// a network, the state's cache of the load's features p, d follows the load's
    /// direction. Reads the state, writes `force` and the p, d cache. O(r) for a uniform
    /// field alone without warping, O(N_s r) otherwise.
    ///
    /// # Errors
    /// [`StepError::WrongModel`] for a state of another model,
    /// [`StepError::NonFiniteLoad`] or [`StepError::ForceLength`] for a bad load,
    /// [`StepError::ForceModes`] unless `force` is r long; nothing is written then.
    pub fn project(
        &self,
        state: &mut State<'_>,
        load: &Load<'_>,
        force: &mut [Real],
    ) -> Result<(), StepError> {
        if !state.belongs_to(self) {
            return Err(StepError::WrongModel);
        }
        self.check_load(load)?;
        if force.len() != self.modes {
            return Err(StepError::ForceModes);
        }
        self.project_sum(load, state.u, force);
        #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
        self.update_field(state, load);
        Ok(())
    }

    /// **Stage 1 split over stored-node ranges**, for an engine that spreads the projection
    /// over threads: the per-node part of the modal force, Σ_{i ∈ nodes} Φ_iᵀ f_i (with the
    /// warping rotations, the per-node forces and a circular field; scaled for `i16` rows),
    /// into `partial` (r words, overwritten; all zero when the model and load need no per-node
    /// pass). Reads the state only, so disjoint ranges may run on different threads. Sum the
    /// partials of ranges covering every stored node into one r-vector and finish with
    /// [`Model::project_combine`]; the result is [`Model::project`]'s up to the order of the
    /// sum's rounding (a few f32 ulps of the force).
    ///
    /// # Errors
    /// [`StepError::WrongModel`], [`StepError::NonFiniteLoad`] or [`StepError::ForceLength`]
    /// for a bad load, [`StepError::NodeRange`] for a reversed or out-of-bounds range,
    /// [`StepError::ForceModes`] unless `partial` is r long; nothing is written then.
    pub fn project_range(
        &self,
        state: &State<'_>,
        load: &Load<'_>,
        nodes: Range<usize>,
        partial: &mut [Real],
    ) -> Result<(), StepError> {
        if !state.belongs_to(self) {
            return Err(StepError::WrongModel);
        }
        self.check_load(load)?;
        if nodes.start > nodes.end || nodes.end > self.stored {
            return Err(StepError::NodeRange);
        }
        if partial.len() != self.modes {
            return Err(StepError::ForceModes);
        }
        partial.fill(0.0);
        let (forces, circular) = (load.forces, load.circular_field());
        if !(self.warps() || forces.is_some() || circular.is_some()) {
            return Ok(());
        }
        let nodes_load = NodeLoad {
            g: load.acceleration,
            forces,
            circular,
            u: state.u,
        };
        match self.phi {
            PhiRows::F32(rows) => self.project_nodes(rows, &nodes_load, partial, nodes),
            PhiRows::F16(rows) => self.project_nodes(rows, &nodes_load, partial, nodes),
            PhiRows::I16 { rows, scales } => {
                self.project_nodes(rows, &nodes_load, partial, nodes);
                for (f, &s) in partial.iter_mut().zip(scales) {
                    *f *= s;
                }
            }
        }
        Ok(())
    }

    /// Finishes a split stage 1: `force` holds the sum of [`Model::project_range`]'s partials
    /// over every stored node, and gets the uniform field's O(r) term added; with a network
    /// the state's p, d cache follows the load's direction, as [`Model::project`] does.
    ///
    /// # Errors
    /// As [`Model::project`]; nothing is written then.
    pub fn project_combine(
        &self,
        state: &mut State<'_>,
        load: &Load<'_>,
        force: &mut [Real],
    ) -> Result<(), StepError> {
        if !state.belongs_to(self) {
            return Err(StepError::WrongModel);
        }
        self.check_load(load)?;
        if force.len() != self.modes {
            return Err(StepError::ForceModes);
        }
        for (f, uniform) in force.iter_mut().zip(self.uniform_force(load.acceleration)) {
            *f += uniform;
        }
        #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
        self.update_field(state, load);
        Ok(())
    }

    /// **Stage 2, the modal solve**: one Newmark step of size `dt` per mode under the model's
    /// modal law (module doc) for the modal force `force` of [`Model::project`]. O(r). Each
    /// mode's update is computed into the state's scratch and checked first; q, q̇, q̈ change
    /// only if every mode passes.
    ///
    /// # Errors
    /// [`StepError::WrongModel`], [`StepError::BadTimeStep`], [`StepError::ForceModes`]
    /// unless `force` is r long, [`StepError::Overflow`] for a non-finite force or an
    /// update that would overflow; the state is unchanged then.
    pub fn integrate(
        &self,
        state: &mut State<'_>,
        dt: Real,
        force: &[Real],
    ) -> Result<(), StepError> {
        if !state.belongs_to(self) {
            return Err(StepError::WrongModel);
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(StepError::BadTimeStep);
        }
        if force.len() != self.modes {
            return Err(StepError::ForceModes);
        }
        self.integrate_staged(state, dt, Some(force))
    }

    /// **Stage 3a, the stored ũ**: ũ = Φ q of stored nodes `nodes` into `u` (3 per node of
    /// the range), from `row_q`, the q the rows multiply ([`State::reconstruct_parts`]). The
    /// correction's stencil reads the ũ of a node's neighbours, so with warping or a network
    /// ([`Model::keeps_linear_displacements`]) every stored node's ũ is written before any
    /// [`Model::reconstruct_correct`]; disjoint ranges may run on different threads.
    /// O(r) per node.
    ///
    /// # Errors
    /// [`StepError::NodeRange`] if `nodes` is reversed, reaches past the stored nodes, or `u`
    /// is not 3 per node of it, [`StepError::ForceModes`] unless `row_q` is r long; nothing is
    /// written then.
    pub fn reconstruct(
        &self,
        row_q: &[Real],
        nodes: Range<usize>,
        u: &mut [Real],
    ) -> Result<(), StepError> {
        if nodes.start > nodes.end || nodes.end > self.stored || u.len() != 3 * nodes.len() {
            return Err(StepError::NodeRange);
        }
        if row_q.len() != self.modes {
            return Err(StepError::ForceModes);
        }
        let r = self.modes;
        let span = 3 * r * nodes.start..3 * r * nodes.end;
        match self.phi {
            PhiRows::F32(rows) => reconstruct_all(rows.get(span).unwrap_or(&[]), row_q, u),
            PhiRows::F16(rows) => reconstruct_all(rows.get(span).unwrap_or(&[]), row_q, u),
            PhiRows::I16 { rows, .. } => reconstruct_all(rows.get(span).unwrap_or(&[]), row_q, u),
        }
        Ok(())
    }

    /// Whether states of this model keep ũ of every stored node between steps (with warping
    /// or a network), so that [`Model::reconstruct`] must run before
    /// [`Model::reconstruct_correct`].
    pub fn keeps_linear_displacements(&self) -> bool {
        self.uses_warping() || self.has_net()
    }

    /// **Stage 3b, output**: for output nodes `nodes`, ũ = Φ q (or the state's stored ũ),
    /// then with a network the correction u = ũ + δu, into `out` (3 per node of the range,
    /// in output order). Reads the state only, so disjoint ranges may run on different
    /// threads into disjoint slices of the output, with results identical to one call.
    /// O(r) per node without stored ũ, plus one network evaluation per node with a network.
    ///
    /// # Errors
    /// [`StepError::WrongModel`] for a state of another model, [`StepError::NodeRange`] if
    /// `nodes` is reversed, reaches past the output nodes, or `out` is not 3 per node of it;
    /// nothing is written then.
    pub fn reconstruct_correct(
        &self,
        state: &State<'_>,
        nodes: Range<usize>,
        out: &mut [Real],
    ) -> Result<(), StepError> {
        if !state.belongs_to(self) {
            return Err(StepError::WrongModel);
        }
        if nodes.start > nodes.end || nodes.end > self.output || out.len() != 3 * nodes.len() {
            return Err(StepError::NodeRange);
        }
        self.reconstruct_range(state, nodes, out, true);
        Ok(())
    }

    /// Stage 2 on checked arguments: `force` is the given modal force, or `None` for the one
    /// stage 1 left in the state's scratch. On success the state's scratch holds the q the
    /// rows multiply (q, or S q for `i16` rows) for stage 3.
    fn integrate_staged(
        &self,
        s: &mut State<'_>,
        dt: Real,
        force: Option<&[Real]>,
    ) -> Result<(), StepError> {
        let r = self.modes;
        let rho2_f0 = s.period_rho2();
        let (staged_q, rest) = s.scratch.split_at_mut(r.min(s.scratch.len()));
        let (v_new, rest) = rest.split_at_mut(r.min(rest.len()));
        let (a_new, _) = rest.split_at_mut(r.min(rest.len()));
        if let Some(f) = force {
            staged_q.copy_from_slice(f);
        }
        // On a refusal the scratch is put back to the q the rows multiply, which stage 3
        // reads: a refused step leaves every word stage 3 reads as it was.
        let refuse = |staged_q: &mut [Real], q: &[Real]| {
            self.write_row_q(q, staged_q);
            Err(StepError::Overflow)
        };
        if !staged_q.iter().all(|x| x.is_finite()) {
            return refuse(staged_q, s.q);
        }

        // Each mode's update once: staged in the scratch (q over the spent force), checked,
        // then committed. |q_j| · bound ≤ limit for every j is the same test as
        // max_j |q_j| · bound ≤ limit, since rounding is monotone.
        let plan = s.prepared.plan();
        let rho2 = law::deformation::rho2(plan.modes(), s.q);
        let rho2_f = law::period::rho2(plan.modes(), staged_q);
        let whirl = law::whirl::rates(plan.modes(), s.q, s.v);
        let mut overflow = false;
        let modes = plan
            .modes()
            .zip(s.q.iter().zip(s.v.iter()).zip(s.a.iter()))
            .zip(
                staged_q
                    .iter_mut()
                    .zip(v_new.iter_mut())
                    .zip(a_new.iter_mut()),
            );
        for (m, ((&q, &v), &a), ((f, vn), an)) in modes.map(|((m, s), n)| (m, s, n)) {
            let c = law::deformation::damping(&m, rho2, law::whirl::radial_share(&m, &whirl));
            let turning = law::whirl::stiffness(&m, &whirl);
            let (m0, m1) = (
                law::period::mass(m.period, rho2_f0),
                law::period::mass(m.period, rho2_f),
            );
            let s0 = law::period::rescale(ModeState { q, v, a }, c, m0, m1);
            let inv = 1.0 / m1;
            let per_mass = |x: Real| (f64::from(x) * inv) as Real;
            // The centrifugal load of a mass μ is μ ω² q: the share removed scales with it,
            // so per unit mass the whirl's stiffness is the same. With μ = 1 every division
            // is exact and this is the plain law.
            let lambda = finite_sum(f64::from(m.lambda) * inv, turning);
            let n = newmark::step(s0, lambda, per_mass(c), per_mass(*f), dt);
            if !(n.q.is_finite() && n.v.is_finite() && n.a.is_finite())
                || n.q.abs() * self.row_bound > OUTPUT_LIMIT
            {
                overflow = true;
                break;
            }
            (*f, *vn, *an) = (n.q, n.v, n.a);
        }
        if overflow {
            return refuse(staged_q, s.q);
        }
        for (dst, src) in [
            (&mut *s.q, &*staged_q),
            (&mut *s.v, &*v_new),
            (&mut *s.a, &*a_new),
        ] {
            dst.iter_mut().zip(src).for_each(|(d, x)| *d = *x);
        }
        // The spent force's words take the q the rows multiply.
        self.write_row_q(s.q, staged_q);
        s.set_period_rho2(rho2_f);
        Ok(())
    }

    /// ũ of every stored node into the state, when it keeps them.
    fn reconstruct_all_stored(&self, s: &mut State<'_>) {
        let (row_q, u) = s.reconstruct_parts();
        if !u.is_empty() {
            let _ = self.reconstruct(row_q, 0..self.stored, u);
        }
    }

    /// Stage 3b on checked arguments; `correct` false writes ũ alone.
    fn reconstruct_range(
        &self,
        s: &State<'_>,
        nodes: Range<usize>,
        out: &mut [Real],
        correct: bool,
    ) {
        let outputs = self.output_nodes.get(nodes.clone()).unwrap_or(&[]);
        if !s.u.is_empty() {
            for (o, &k) in out.chunks_exact_mut(3).zip(outputs) {
                let k = k as usize;
                if let Some(uk) = s.u.get(3 * k..3 * k + 3) {
                    o.copy_from_slice(uk);
                }
            }
        } else {
            let row_q = s.scratch.get(..self.modes).unwrap_or(&[]);
            match self.phi {
                PhiRows::F32(rows) => reconstruct_some(rows, outputs, row_q, out),
                PhiRows::F16(rows) => reconstruct_some(rows, outputs, row_q, out),
                PhiRows::I16 { rows, .. } => reconstruct_some(rows, outputs, row_q, out),
            }
        }
        #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
        if correct {
            self.correct_outputs(s, nodes, out);
        }
        #[cfg(not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")))]
        let _ = (correct, nodes);
    }

    /// Mode j's modal mass at ρ_f² = `rho2` (`crate::law::period`); 1 without a period
    /// correction.
    pub(super) fn mass_factor(&self, j: usize, rho2: Real) -> f64 {
        let mut period = [0.0; 3];
        if let Some(c) = self.period_correction.get(3 * j..3 * j + 3) {
            period.copy_from_slice(c);
        }
        law::period::mass(period, rho2)
    }

    /// The uniform field's modal force, `(Φᵀ M e_a) · g` per mode, in mode order: O(r).
    fn uniform_force(&self, g: [Real; 3]) -> impl Iterator<Item = Real> + '_ {
        let r = self.modes;
        let (p0, rest) = self.projection.split_at(r.min(self.projection.len()));
        let (p1, p2) = rest.split_at(r.min(rest.len()));
        p0.iter()
            .zip(p1)
            .zip(p2)
            .map(move |((&a, &b), &c)| a * g[0] + b * g[1] + c * g[2])
    }

    /// `force = Φᵀ f` (r words) for the checked load; with warping, the rotations from the
    /// previous ũ `u`. For `i16` rows the per-node sum Φ̂ᵀ f is taken in `force` first and
    /// scaled once, `force_j = p_j · g + s_j (Φ̂ᵀ f)_j`.
    fn project_sum(&self, load: &Load<'_>, u: &[Real], force: &mut [Real]) {
        let (g, forces, circular) = (load.acceleration, load.forces, load.circular_field());
        let per_node = self.warps() || forces.is_some() || circular.is_some();
        let nodes = NodeLoad {
            g,
            forces,
            circular,
            u,
        };
        match self.phi {
            PhiRows::I16 { rows, scales } if per_node => {
                debug_assert!(scales.len() == self.modes);
                force.fill(0.0);
                self.project_nodes(rows, &nodes, force, 0..self.stored);
                let columns = self.uniform_force(g).zip(scales);
                for (f, (uniform, &s)) in force.iter_mut().zip(columns) {
                    *f = uniform + s * *f;
                }
            }
            _ => {
                for (f, uniform) in force.iter_mut().zip(self.uniform_force(g)) {
                    *f = uniform;
                }
                if per_node {
                    match self.phi {
                        PhiRows::F32(rows) => {
                            self.project_nodes(rows, &nodes, force, 0..self.stored)
                        }
                        PhiRows::F16(rows) => {
                            self.project_nodes(rows, &nodes, force, 0..self.stored)
                        }
                        PhiRows::I16 { .. } => {}
                    }
                }
            }
        }
    }

    /// Whether this step applies the warping rotations.
    fn warps(&self) -> bool {
        cfg!(feature = "warping") && self.warping
    }

    /// `force += Σ_i Φ_iᵀ f_i` over the stored nodes, rows of one precision (unscaled for
    /// `i16`); with warping, each node's force rotated as [`Self::project_warped`] says.
    fn project_nodes<R: Row>(
        &self,
        rows: &[R],
        load: &NodeLoad<'_>,
        force: &mut [Real],
        range: Range<usize>,
    ) {
        #[cfg(feature = "warping")]
        if self.warping {
            self.project_warped(rows, load, force, range);
            return;
        }
        let r = self.modes;
        let (lo, hi) = (range.start, range.end);
        let nodes = rows
            .get(3 * r * lo..3 * r * hi)
            .unwrap_or(&[])
            .chunks_exact(3 * r)
            .zip(self.masses.get(lo..hi).unwrap_or(&[]))
            .zip(
                self.rest_positions
                    .get(3 * lo..3 * hi)
                    .unwrap_or(&[])
                    .chunks_exact(3),
            );
        for (i, ((rows, &m), x)) in (lo..).zip(nodes) {
            let fi = node_force(load.forces, load.circular, i, x, m);
            let (x0, rest) = rows.split_at(r);
            let (x1, x2) = rest.split_at(r);
            axpy3(force, x0, x1, x2, fi);
        }
    }

    /// The warped per-node sum: each stencil node's total force `f_i + m_i g` un-rotated by
    /// R_iᵀ (from the previous ũ), entering as `Φ_iᵀ (f_i + (R_iᵀ − I)(f_i + m_i g))`.
    #[cfg(feature = "warping")]
    fn project_warped<R: Row>(
        &self,
        rows: &[R],
        load: &NodeLoad<'_>,
        force: &mut [Real],
        range: Range<usize>,
    ) {
        use crate::warping::{axial_vector, rodrigues, unrotate_delta};
        let Some(st) = self.stencil else {
            return;
        };
        let (g, u) = (load.g, load.u);
        let r = self.modes;
        let (first, end) = (range.start, range.end);
        let rows = rows
            .get(3 * r * first..3 * r * end)
            .unwrap_or(&[])
            .chunks_exact(3 * r);
        let offsets = st.offsets.get(first..=end).unwrap_or(&[]);
        let starts = offsets.iter().zip(offsets.iter().skip(1));
        let rests = self
            .rest_positions
            .get(3 * first..3 * end)
            .unwrap_or(&[])
            .chunks_exact(3);
        let masses = self.masses.get(first..end).unwrap_or(&[]);
        let per_node = load.forces.is_some() || load.circular.is_some();
        for (i, (((rows, &m), (&lo, &hi)), x)) in
            (first..).zip(rows.zip(masses.iter()).zip(starts).zip(rests))
        {
            let fi = node_force(load.forces, load.circular, i, x, m);
            let (lo, hi) = (lo as usize, hi as usize);
            let mut total = fi;
            if hi > lo {
                let nb = st.neighbours.get(lo..hi).unwrap_or(&[]);
                let wt = st.weights.get(3 * lo..3 * hi).unwrap_or(&[]);
                let w = axial_vector(i, nb, wt, u);
                let body = [fi[0] + m * g[0], fi[1] + m * g[1], fi[2] + m * g[2]];
                let d = unrotate_delta(w, rodrigues(w), body);
                total = [fi[0] + d[0], fi[1] + d[1], fi[2] + d[2]];
            }
            if per_node || total != [0.0; 3] {
                let (x0, rest) = rows.split_at(r);
                let (x1, x2) = rest.split_at(r);
                axpy3(force, x0, x1, x2, total);
            }
        }
    }

    /// The q the rows multiply into `dst` (r words): q itself, or for `i16` rows S q.
    pub(crate) fn write_row_q(&self, q: &[Real], dst: &mut [Real]) {
        match self.phi {
            PhiRows::I16 { scales, .. } => {
                debug_assert!(dst.len() == q.len() && scales.len() == q.len());
                for ((d, &x), &s) in dst.iter_mut().zip(q).zip(scales) {
                    *d = x * s;
                }
            }
            _ => dst.iter_mut().zip(q).for_each(|(d, &x)| *d = x),
        }
    }

    /// Brings the state's p, d cache up to date for `load`'s field.
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    pub(super) fn update_field(&self, s: &mut State<'_>, load: &Load<'_>) {
        use crate::correction::{potential_digression, unit_direction};
        let Some(n) = &self.net else {
            return;
        };
        #[cfg(feature = "circular")]
        if let Some(cf) = load.circular.filter(|cf| cf.magnitude() != 0.0) {
            let key = FieldKey::Circular(cf.axis(), cf.point());
            if key != s.field() {
                s.set_field(key);
                crate::correction::circular_potential(
                    &n.st,
                    self.output_nodes,
                    cf.axis(),
                    cf.point(),
                    s.pd,
                );
            }
            return;
        }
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
            if key != s.field() {
                s.set_field(key);
                potential_digression(&n.st, self.output_nodes, e, s.pd);
            }
        }
    }

    /// Overwrites `out` (output nodes `nodes`) with u = ũ + δu when the model has a network.
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    fn correct_outputs(&self, s: &State<'_>, nodes: Range<usize>, out: &mut [Real]) {
        let (Some(n), Some(st)) = (&self.net, self.stencil) else {
            return;
        };
        // The prepared words belong to this model (checked with the state), so the view exists.
        let Some(wide) = crate::batch::WideNet::view(&n.net, s.prepared.wide()) else {
            return;
        };
        let pd = s.pd.get(2 * nodes.start..2 * nodes.end).unwrap_or(&[]);
        let outputs = self.output_nodes.get(nodes).unwrap_or(&[]);
        self.correct_batched(&wide, n, st, outputs, s.u, pd, out);
    }

    #[cfg(all(
        test,
        any(feature = "net-f32", feature = "net-i16", feature = "net-i8")
    ))]
    /// The correction one node at a time (`crate::correction::correct_node`): the oracle the
    /// batched path is tested against.
    pub(super) fn correct_scalar(
        &self,
        net: &crate::net::Net<'_>,
        n: &super::ModelNet<'_>,
        st: super::Stencil<'_>,
        u_all: &[Real],
        pd_all: &[Real],
        out: &mut [Real],
    ) {
        for ((o, &k), pd) in out
            .chunks_exact_mut(3)
            .zip(self.output_nodes)
            .zip(pd_all.chunks_exact(2))
        {
            let k = k as usize;
            let (Some(&lo), Some(&hi)) = (st.offsets.get(k), st.offsets.get(k + 1)) else {
                continue;
            };
            let (lo, hi) = (lo as usize, hi as usize);
            let nb = st.neighbours.get(lo..hi).unwrap_or(&[]);
            let wt = st.weights.get(3 * lo..3 * hi).unwrap_or(&[]);
            if let Some(u) =
                crate::correction::correct_node(net, &n.st, k, nb, wt, u_all, pd[0], pd[1])
            {
                o.copy_from_slice(&u);
            }
        }
    }

    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    /// The correction over batches of [`crate::batch::LANES`] of the output nodes `outputs`
    /// (stored-node indices; `pd_all` and `out` theirs) in structure-of-arrays form
    /// (`crate::batch::correct`): per batch, gather ũ, w (from the stencil), g, h and p, d
    /// into lanes on the stack, correct, and add δu to `out`. Each lane's arithmetic is its
    /// own, so how the nodes fall into batches does not change any result.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn correct_batched(
        &self,
        wide: &crate::batch::WideNet<'_>,
        n: &super::ModelNet<'_>,
        st: super::Stencil<'_>,
        outputs: &[u32],
        u_all: &[Real],
        pd_all: &[Real],
        out: &mut [Real],
    ) {
        use crate::batch::LANES;
        let mut lanes = [0.0 as Real; BATCH_LANE_WORDS];
        let mut activations = crate::batch::Scratch::new();
        let scratch = &mut lanes[..];
        let (u, rest) = scratch.split_at_mut((3 * LANES).min(scratch.len()));
        let (w, rest) = rest.split_at_mut((3 * LANES).min(rest.len()));
        let (gh, rest) = rest.split_at_mut((2 * LANES).min(rest.len()));
        let (pd, rest) = rest.split_at_mut((2 * LANES).min(rest.len()));
        let (du, _) = rest.split_at_mut((3 * LANES).min(rest.len()));
        let batches = out
            .chunks_mut(3 * LANES)
            .zip(outputs.chunks(LANES))
            .zip(pd_all.chunks(2 * LANES));
        for ((out, nodes), pd_in) in batches {
            let m = nodes.len();
            // A lane without a stencil row keeps ũ = 0, so its δu = s · y is exactly 0 (the
            // scalar path leaves such a node uncorrected too).
            u.fill(0.0);
            w.fill(0.0);
            gh.fill(0.0);
            for (i, &k) in nodes.iter().enumerate() {
                let k = k as usize;
                let (Some(&lo), Some(&hi)) = (st.offsets.get(k), st.offsets.get(k + 1)) else {
                    continue;
                };
                let (lo, hi) = (lo as usize, hi as usize);
                let nb = st.neighbours.get(lo..hi).unwrap_or(&[]);
                let wt = st.weights.get(3 * lo..3 * hi).unwrap_or(&[]);
                let wk = crate::warping::axial_vector(k, nb, wt, u_all);
                let uk = u_all.get(3 * k..3 * k + 3).unwrap_or(&[0.0; 3]);
                if let (Some(ud), Some(wd)) =
                    (u.get_mut(3 * i..3 * i + 3), w.get_mut(3 * i..3 * i + 3))
                {
                    ud.copy_from_slice(uk);
                    wd.copy_from_slice(&wk);
                }
                if let Some(d) = gh.get_mut(2 * i..2 * i + 2) {
                    d[0] = n.st.geodesic.get(k).copied().unwrap_or(0.0);
                    d[1] = n.st.hold.get(k).copied().unwrap_or(0.0);
                }
            }
            if let Some(p) = pd.get_mut(..2 * m) {
                p.copy_from_slice(pd_in);
            }
            let (Some(ub), Some(wb), Some(gb), Some(pb), Some(db)) = (
                u.get(..3 * m),
                w.get(..3 * m),
                gh.get(..2 * m),
                pd.get(..2 * m),
                du.get_mut(..3 * m),
            ) else {
                continue;
            };
            let (r, nu) = (n.st.radius, n.st.poisson);
            if crate::batch::correct_with(wide, &mut activations, r, nu, ub, wb, gb, pb, db).is_ok()
            {
                for (o, d) in out.iter_mut().zip(db.iter()) {
                    *o += *d;
                }
            }
        }
    }

    /// The eight network inputs `[|ũ|, |w|, ∠(ũ, w), g, p, d, ν, h]` of output node `output`
    /// for the state's current ũ and cached load direction (as the last [`Model::step`] used
    /// them, before the guard's clamp). `None` without a network, for a state of another
    /// model, an index out of range or a non-finite feature.
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    pub fn correction_features(
        &self,
        state: &State<'_>,
        output: usize,
    ) -> Option<[Real; crate::net::INPUTS]> {
        if !state.belongs_to(self) {
            return None;
        }
        let n = self.net.as_ref()?;
        let (k, neighbours, weights) = self.output_stencil(output)?;
        let pd = state.pd.get(2 * output..2 * output + 2)?;
        crate::correction::node_features(&n.st, k, neighbours, weights, state.u, pd[0], pd[1])
            .map(|(f, _)| f)
    }

    /// Output node `output`'s stored-node index and its stencil row (neighbours, weights).
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    fn output_stencil(&self, output: usize) -> Option<(usize, &'a [u32], &'a [Real])> {
        let st = self.stencil?;
        let k = *self.output_nodes.get(output)? as usize;
        let lo = *st.offsets.get(k)? as usize;
        let hi = *st.offsets.get(k + 1)? as usize;
        Some((
            k,
            st.neighbours.get(lo..hi)?,
            st.weights.get(3 * lo..3 * hi)?,
        ))
    }

    /// The displacement of output node `output` that the network's correction is added to,
    /// for the state's current ũ: ũ itself, or W_MW(w) ũ for a
    /// [`crate::net::CorrectionBase::ModalWarping`] network. [`Model::step`]'s output minus
    /// this is the correction δu, which the guard bounds by `Net::correction_bound` times the
    /// unit-sphere radius. `None` without a network, for a state of another model or an index
    /// out of range.
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    pub fn correction_base(&self, state: &State<'_>, output: usize) -> Option<[Real; 3]> {
        if !state.belongs_to(self) {
            return None;
        }
        let n = self.net.as_ref()?;
        let (k, neighbours, weights) = self.output_stencil(output)?;
        Some(crate::correction::correction_base(
            n.net.base(),
            k,
            neighbours,
            weights,
            state.u,
        ))
    }

    /// R_i = exp(\[w_i\]×) of stored node `node` from the state's current ũ (the rotation the
    /// next step un-rotates its force by); identity for a node without a stencil row. `None`
    /// if the node is out of range, the model has no warping, or the state is another model's.
    #[cfg(feature = "warping")]
    pub fn node_rotation(&self, state: &State<'_>, node: usize) -> Option<[[Real; 3]; 3]> {
        if !self.warping || node >= self.stored || !state.belongs_to(self) {
            return None;
        }
        let st = self.stencil?;
        let lo = *st.offsets.get(node)? as usize;
        let hi = *st.offsets.get(node + 1)? as usize;
        let w = crate::warping::axial_vector(
            node,
            st.neighbours.get(lo..hi)?,
            st.weights.get(3 * lo..3 * hi)?,
            state.u,
        );
        Some(crate::warping::rotation_matrix(w))
    }
}

/// What the per-node force pass reads of a step's load, and the previous ũ for the rotations.
struct NodeLoad<'l> {
    #[cfg_attr(not(feature = "warping"), allow(dead_code))]
    g: [Real; 3],
    forces: Option<&'l [Real]>,
    circular: Option<&'l crate::load::CircularField>,
    #[cfg_attr(not(feature = "warping"), allow(dead_code))]
    u: &'l [Real],
}

/// ũ_i = Φ_i q of every node, rows of one precision (`q` already scaled for `i16`).
fn reconstruct_all<R: Row>(rows: &[R], q: &[Real], u: &mut [Real]) {
    let r = q.len();
    for (ui, rows) in u.chunks_exact_mut(3).zip(rows.chunks_exact(3 * r)) {
        ui.copy_from_slice(&node_displacement(rows, q));
    }
}

/// ũ_k = Φ_k q of each output node `k` into `out`, rows of one precision.
fn reconstruct_some<R: Row>(rows: &[R], nodes: &[u32], q: &[Real], out: &mut [Real]) {
    let r = q.len();
    for (o, &k) in out.chunks_exact_mut(3).zip(nodes) {
        let k = k as usize;
        if let Some(rows) = rows.get(3 * r * k..3 * r * (k + 1)) {
            o.copy_from_slice(&node_displacement(rows, q));
        }
    }
}

/// `a + b` as the `f32` a step uses, clamped to its range (`b` ≥ 0, both finite).
fn finite_sum(a: f64, b: f64) -> Real {
    (a + b).min(f64::from(Real::MAX)) as Real
}
