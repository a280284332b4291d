//! One instance of a [`Model`]: the modal state and what the step caches, in caller memory.
//!
//! Layout of the storage, in f32 words (r modes, N_s stored nodes, N_o output nodes):
//!
//! | words | what |
//! |---|---|
//! | [`STATE_HEADER_WORDS`] | the model's CRC (two exact 16-bit halves), the field the p, d cache was computed for |
//! | 3 r | q, q̇, q̈ |
//! | 1 | the modal law's memory: ρ_f² of the last step's period correction (0 at rest and without one), from which its modal masses follow |
//! | 3 N_s | ũ of every stored node after the last step (warping or a network; 0 otherwise) |
//! | 2 N_o | p, d per output node (network only) |
//! | 3 r | scratch: the modal force and the staged Newmark update |
//!
//! Everything a step needs between calls lives in the storage (the header included), so a
//! `State` is only a typed view: the same words can be viewed again later without a reset.
//! What every instance derives from the model alike (the widened network weights) is not
//! here but in the [`Prepared`] the state borrows.

// The p, d cache is the network's; without one it stays unread.
#![cfg_attr(
    not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")),
    allow(dead_code)
)]

use super::{Model, Prepared};
use crate::{LoadError, Real, StepError};

/// Words at the start of a state's storage: model identity, cached field.
pub const STATE_HEADER_WORDS: usize = 16;

/// Words of the modal law's memory after q, q̇, q̈: ρ_f² of the last step.
pub(crate) const LAW_WORDS: usize = 1;

const CRC_LO: usize = 0;
const CRC_HI: usize = 1;
/// Reserved, 0 (a state written by an earlier runtime may hold 1 here).
const RESERVED: usize = 2;
const FIELD_TAG: usize = 3;
const FIELD_A: usize = 4;
const FIELD_B: usize = 7;
const MARK: usize = 10;
/// The word at [`MARK`] of every state: "DWS1" as f32 bits (a finite 861.3), so that words
/// never written by [`State::new`] (zeroed memory, say) carry no identity at all.
const MARK_VALUE: u32 = u32::from_le_bytes(*b"1SWD");

/// What the cached p, d depend on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum FieldKey {
    /// A directional field's unit direction (0 before any load).
    Directional([Real; 3]),
    /// A circular field's unit axis and point.
    #[cfg_attr(not(feature = "circular"), allow(dead_code))]
    Circular([Real; 3], [Real; 3]),
}

/// The shape of a model's state, and the identity a state is checked against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct StateDims {
    pub crc: u32,
    pub modes: usize,
    pub stored: usize,
    pub output: usize,
    pub keep_u: bool,
    pub net: bool,
}

impl StateDims {
    pub fn of(model: &Model<'_>) -> Self {
        let net = model.has_net();
        Self {
            crc: model.crc(),
            modes: model.mode_count(),
            stored: model.stored_node_count(),
            output: model.output_node_count(),
            keep_u: model.uses_warping() || net,
            net,
        }
    }

    fn u_len(&self) -> usize {
        if self.keep_u { 3 * self.stored } else { 0 }
    }

    fn pd_len(&self) -> usize {
        if self.net { 2 * self.output } else { 0 }
    }

    fn scratch_len(&self) -> usize {
        3 * self.modes
    }

    /// Total words. The model's counts come from a validated asset whose arrays are that
    /// large, so these sums do not overflow.
    pub fn len(&self) -> usize {
        STATE_HEADER_WORDS
            + 3 * self.modes
            + LAW_WORDS
            + self.u_len()
            + self.pd_len()
            + self.scratch_len()
    }
}

/// One instance of a [`Model`]: q, q̇, q̈, the warping ũ, the p, d cache and scratch, in
/// caller storage of [`Model::state_len`] f32 words, borrowing the model's [`Prepared`].
#[derive(Debug)]
pub struct State<'s> {
    pub(crate) dims: StateDims,
    pub(crate) head: &'s mut [Real],
    pub(crate) q: &'s mut [Real],
    pub(crate) v: &'s mut [Real],
    pub(crate) a: &'s mut [Real],
    /// The modal law's memory ([`LAW_WORDS`]): ρ_f² of the last step.
    pub(crate) law: &'s mut [Real],
    /// ũ of every stored node after the last step (warping or network; empty otherwise).
    pub(crate) u: &'s mut [Real],
    /// (p, d) per output node (network only).
    pub(crate) pd: &'s mut [Real],
    pub(crate) scratch: &'s mut [Real],
    /// What every instance of the model shares (the widened network weights).
    pub(crate) prepared: Prepared<'s>,
}

/// Splits up to `n` words off `buf` (fewer only if `buf` is shorter, which the callers
/// exclude).
fn take<'s>(buf: &mut &'s mut [Real], n: usize) -> &'s mut [Real] {
    let whole = core::mem::take(buf);
    let (head, tail) = whole.split_at_mut(n.min(whole.len()));
    *buf = tail;
    head
}

impl<'s> State<'s> {
    /// The model CRC a state's first [`STATE_HEADER_WORDS`] words carry (two exact 16-bit
    /// halves, beside a fixed mark), or `None` if they are not a state's header: what a caller
    /// holding only a pointer reads before trusting the words' length (the CRC fixes the
    /// model, and so the length).
    pub fn header_crc(head: &[Real]) -> Option<u32> {
        if head.get(MARK).map(|m| m.to_bits()) != Some(MARK_VALUE) {
            return None;
        }
        let half =
            |x: Real| ((0.0..=65535.0).contains(&x) && (x as u32) as Real == x).then_some(x as u32);
        match (head.get(CRC_LO).copied(), head.get(CRC_HI).copied()) {
            (Some(lo), Some(hi)) => Some(half(lo)? | half(hi)? << 16),
            _ => None,
        }
    }

    /// A state of `model` at rest (q = q̇ = q̈ = 0, ũ = 0), in the first
    /// [`Model::state_len`] words of `storage` (any further words are left untouched),
    /// borrowing `prepared`.
    ///
    /// # Errors
    /// [`LoadError::WrongPrepared`] if `prepared` was built for another model,
    /// [`LoadError::StorageTooSmall`] if `storage` is shorter than [`Model::state_len`];
    /// nothing is written then.
    pub fn new(
        model: &Model<'_>,
        prepared: &Prepared<'s>,
        storage: &'s mut [Real],
    ) -> Result<Self, LoadError> {
        if !prepared.belongs_to(model) {
            return Err(LoadError::WrongPrepared);
        }
        let dims = StateDims::of(model);
        if storage.len() < dims.len() {
            return Err(LoadError::StorageTooSmall);
        }
        let mut state = Self::view(dims, *prepared, storage);
        state.head.fill(0.0);
        if let Some(h) = state.head.get_mut(CRC_LO..=CRC_HI) {
            h[0] = (dims.crc & 0xFFFF) as Real;
            h[1] = (dims.crc >> 16) as Real;
        }
        if let Some(m) = state.head.get_mut(MARK) {
            *m = Real::from_bits(MARK_VALUE);
        }
        state.clear(model);
        Ok(state)
    }

    /// The state a previous [`State::new`] (and any steps since) left in `storage`, viewed
    /// again without a reset — for callers that keep the words between frames and re-wrap
    /// them (through a C ABI, say). Checks that the words carry `model`'s CRC and hold only
    /// values a step can leave.
    ///
    /// # Errors
    /// [`LoadError::WrongPrepared`] if `prepared` was built for another model,
    /// [`LoadError::StorageTooSmall`] if `storage` is shorter than [`Model::state_len`],
    /// [`LoadError::BadState`] if it holds another model's state or invalid values.
    pub fn resume(
        model: &Model<'_>,
        prepared: &Prepared<'s>,
        storage: &'s mut [Real],
    ) -> Result<Self, LoadError> {
        let state = Self::attach(model, prepared, storage)?;
        let finite = state.head.iter().all(|x| x.is_finite())
            && [
                &*state.q,
                &*state.v,
                &*state.a,
                &*state.law,
                &*state.u,
                &*state.pd,
            ]
            .iter()
            .all(|xs| xs.iter().all(|x| x.is_finite()));
        let q_max = state.q.iter().fold(0.0 as Real, |m, x| m.max(x.abs()));
        if !finite || q_max * model.row_bound > super::validate::OUTPUT_LIMIT {
            return Err(LoadError::BadState);
        }
        Ok(state)
    }

    /// The state a previous [`State::new`] (and any steps since) left in `storage`, viewed
    /// again in O(1): only the identity in the header is checked (the model's CRC and the
    /// two tags), not the values. For a caller
    /// that keeps the words between steps and re-wraps them every frame — a C ABI, say —
    /// where [`State::resume`]'s full check would cost a pass over the words each step.
    /// The words must be ones only the runtime has written: values changed behind its back
    /// give wrong (but never out-of-bounds) results; use [`State::resume`] for words of
    /// unknown origin.
    ///
    /// # Errors
    /// [`LoadError::WrongPrepared`] if `prepared` was built for another model,
    /// [`LoadError::StorageTooSmall`] if `storage` is shorter than [`Model::state_len`],
    /// [`LoadError::BadState`] if its header is not that of a state of `model`.
    pub fn attach(
        model: &Model<'_>,
        prepared: &Prepared<'s>,
        storage: &'s mut [Real],
    ) -> Result<Self, LoadError> {
        if !prepared.belongs_to(model) {
            return Err(LoadError::WrongPrepared);
        }
        let dims = identify(model, storage)?;
        Ok(Self::view(dims, *prepared, storage))
    }

    /// This state's modal words, read-only ([`StateView`]).
    pub fn as_view(&self) -> StateView<'_> {
        StateView {
            dims: self.dims,
            q: self.q,
            v: self.v,
            a: self.a,
            law: self.law,
        }
    }

    /// The typed view of `storage` (at least `dims.len()` words) for `dims`, as it is.
    pub(crate) fn view(dims: StateDims, prepared: Prepared<'s>, storage: &'s mut [Real]) -> Self {
        let mut rest = storage;
        Self {
            dims,
            head: take(&mut rest, STATE_HEADER_WORDS),
            q: take(&mut rest, dims.modes),
            v: take(&mut rest, dims.modes),
            a: take(&mut rest, dims.modes),
            law: take(&mut rest, LAW_WORDS),
            u: take(&mut rest, dims.u_len()),
            pd: take(&mut rest, dims.pd_len()),
            scratch: take(&mut rest, dims.scratch_len()),
            prepared,
        }
    }

    /// Whether this state was made for `model` (and borrows its prepared data).
    pub(crate) fn belongs_to(&self, model: &Model<'_>) -> bool {
        self.dims == StateDims::of(model) && self.prepared.belongs_to(model)
    }

    fn check(&self, model: &Model<'_>) -> Result<(), StepError> {
        if self.belongs_to(model) {
            Ok(())
        } else {
            Err(StepError::WrongModel)
        }
    }

    /// The period correction's ρ_f² of the last step, as stored (0 at rest, after
    /// [`State::set_state`] and without a correction).
    pub(crate) fn period_rho2(&self) -> Real {
        self.law.first().copied().unwrap_or(0.0)
    }

    /// Stores the period correction's ρ_f² for the next step.
    pub(crate) fn set_period_rho2(&mut self, rho2: Real) {
        if let Some(w) = self.law.first_mut() {
            *w = rho2;
        }
    }

    /// The CRC of the model this state was made for ([`Model::crc`]).
    pub fn model_crc(&self) -> u32 {
        self.dims.crc
    }

    /// Back to rest; the model's p, d for a zero load direction.
    fn clear(&mut self, model: &Model<'_>) {
        self.q.fill(0.0);
        self.v.fill(0.0);
        self.a.fill(0.0);
        self.u.fill(0.0);
        self.scratch.fill(0.0);
        self.set_period_rho2(0.0);
        self.set_field(FieldKey::Directional([0.0; 3]));
        #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
        if let Some(n) = &model.net {
            crate::correction::potential_digression(&n.st, model.output_nodes, [0.0; 3], self.pd);
        }
        #[cfg(not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")))]
        let _ = model;
    }

    /// Back to rest: q = q̇ = q̈ = 0 (and ũ = 0, so every R_i = I).
    ///
    /// # Errors
    /// [`StepError::WrongModel`] for a state of another model (then nothing changes).
    pub fn reset(&mut self, model: &Model<'_>) -> Result<(), StepError> {
        self.check(model)?;
        self.clear(model);
        Ok(())
    }

    /// Replaces the modal state (e.g. to resume a saved simulation). With warping or a
    /// network, ũ of the stored nodes is recomputed from the new q so the next step's
    /// rotations follow it. With a period correction ([`Model::period_correction`]) the given
    /// q̇ is taken as that of unit modal masses (the state at rest's).
    ///
    /// # Errors
    /// [`StepError::WrongModel`] for a state of another model, [`StepError::StateLength`]
    /// unless each slice is r long, [`StepError::NonFiniteLoad`] for a non-finite value,
    /// [`StepError::Overflow`] if `Φ q` could overflow. The state is unchanged on error.
    pub fn set_state(
        &mut self,
        model: &Model<'_>,
        q: &[Real],
        v: &[Real],
        a: &[Real],
    ) -> Result<(), StepError> {
        self.check(model)?;
        let r = self.dims.modes;
        if q.len() != r || v.len() != r || a.len() != r {
            return Err(StepError::StateLength);
        }
        if !q.iter().chain(v).chain(a).all(|x| x.is_finite()) {
            return Err(StepError::NonFiniteLoad);
        }
        let q_max = q.iter().fold(0.0 as Real, |m, x| m.max(x.abs()));
        if q_max * model.row_bound > super::validate::OUTPUT_LIMIT {
            return Err(StepError::Overflow);
        }
        self.q.copy_from_slice(q);
        self.v.copy_from_slice(v);
        self.a.copy_from_slice(a);
        self.set_period_rho2(0.0);
        let (row_q, _) = self.scratch.split_at_mut(r.min(self.scratch.len()));
        model.write_row_q(self.q, row_q);
        if !self.u.is_empty() {
            let _ = model.reconstruct(row_q, 0..self.dims.stored, self.u);
        }
        Ok(())
    }

    /// What [`Model::reconstruct`] reads and writes, split so that threads can each take a
    /// range of the stored nodes: the q the mode rows multiply (r words, as the last
    /// [`Model::integrate`] or [`State::set_state`] left it) and ũ of every stored node (3
    /// per node; empty unless [`Model::keeps_linear_displacements`]).
    pub fn reconstruct_parts(&mut self) -> (&[Real], &mut [Real]) {
        let r = self.dims.modes;
        (self.scratch.get(..r).unwrap_or(&[]), &mut *self.u)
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

    /// ũ of every stored node after the last step (3 each), kept with warping or a network;
    /// empty otherwise.
    pub fn linear_displacements(&self) -> &[Real] {
        self.u
    }

    /// Modal energy `½ Σ_j μ_j q̇_j² + ½ qᵀΛq` ([`StateView::modal_energy`]).
    ///
    /// # Errors
    /// [`StepError::WrongModel`] for a state of another model.
    pub fn modal_energy(&self, model: &Model<'_>) -> Result<Real, StepError> {
        self.as_view().modal_energy(model)
    }

    /// The modal masses μ_j the last step used ([`StateView::modal_masses`]).
    ///
    /// # Errors
    /// [`StepError::WrongModel`] for a state of another model, [`StepError::StateLength`]
    /// unless `out` is r long (then nothing is written).
    pub fn modal_masses(&self, model: &Model<'_>, out: &mut [Real]) -> Result<(), StepError> {
        self.as_view().modal_masses(model, out)
    }

    /// The field the p, d cache was computed for.
    pub(crate) fn field(&self) -> FieldKey {
        let at = |i: usize| self.head.get(i).copied().unwrap_or(0.0);
        let a = [at(FIELD_A), at(FIELD_A + 1), at(FIELD_A + 2)];
        let b = [at(FIELD_B), at(FIELD_B + 1), at(FIELD_B + 2)];
        if at(FIELD_TAG) == 1.0 {
            FieldKey::Circular(a, b)
        } else {
            FieldKey::Directional(a)
        }
    }

    pub(crate) fn set_field(&mut self, key: FieldKey) {
        let (tag, a, b) = match key {
            FieldKey::Directional(a) => (0.0, a, [0.0; 3]),
            FieldKey::Circular(a, b) => (1.0, a, b),
        };
        if let Some(h) = self.head.get_mut(FIELD_TAG..FIELD_B + 3) {
            h[0] = tag;
            h[1..4].copy_from_slice(&a);
            h[4..7].copy_from_slice(&b);
        }
    }
}

/// The shape of `model`'s states, if `storage` is long enough for one and its header is that
/// of a state of `model` (the CRC and the two tags; the values are not checked).
fn identify(model: &Model<'_>, storage: &[Real]) -> Result<StateDims, LoadError> {
    let dims = StateDims::of(model);
    if storage.len() < dims.len() {
        return Err(LoadError::StorageTooSmall);
    }
    let tag = |x: Real| x == 0.0 || x == 1.0;
    let head = storage.get(..STATE_HEADER_WORDS).unwrap_or(&[]);
    let word = |i: usize| head.get(i).copied().unwrap_or(Real::NAN);
    if State::header_crc(head) != Some(dims.crc) || !tag(word(RESERVED)) || !tag(word(FIELD_TAG)) {
        return Err(LoadError::BadState);
    }
    Ok(dims)
}

/// A read-only view of a state's modal words — q, q̇, q̈ and what the modal masses depend
/// on — for a caller that holds the words without the right to change them (an engine's
/// inspector, a saved state, a C caller's `const` pointer). [`State::as_view`] gives one of a
/// live state.
#[derive(Clone, Copy, Debug)]
pub struct StateView<'s> {
    dims: StateDims,
    q: &'s [Real],
    v: &'s [Real],
    a: &'s [Real],
    law: &'s [Real],
}

impl<'s> StateView<'s> {
    /// The state a [`State::new`] (and any steps since) left in `storage`, viewed read-only
    /// in O(1), with [`State::attach`]'s checks: only the identity in the header, not the
    /// values.
    ///
    /// # Errors
    /// [`LoadError::StorageTooSmall`] if `storage` is shorter than [`Model::state_len`],
    /// [`LoadError::BadState`] if its header is not that of a state of `model`.
    pub fn attach(model: &Model<'_>, storage: &'s [Real]) -> Result<Self, LoadError> {
        let dims = identify(model, storage)?;
        let r = dims.modes;
        let words = |k: usize| {
            let at = STATE_HEADER_WORDS + k * r;
            storage.get(at..at + r).unwrap_or(&[])
        };
        Ok(Self {
            dims,
            q: words(0),
            v: words(1),
            a: words(2),
            law: {
                let at = STATE_HEADER_WORDS + 3 * r;
                storage.get(at..at + LAW_WORDS).unwrap_or(&[])
            },
        })
    }

    /// Modal displacements q (r).
    pub fn q(&self) -> &'s [Real] {
        self.q
    }

    /// Modal velocities q̇ (r).
    pub fn velocities(&self) -> &'s [Real] {
        self.v
    }

    /// Modal accelerations q̈ (r).
    pub fn accelerations(&self) -> &'s [Real] {
        self.a
    }

    /// The CRC of the model this state was made for ([`Model::crc`]).
    pub fn model_crc(&self) -> u32 {
        self.dims.crc
    }

    fn check(&self, model: &Model<'_>) -> Result<(), StepError> {
        if self.dims == StateDims::of(model) {
            Ok(())
        } else {
            Err(StepError::WrongModel)
        }
    }

    /// Modal energy `½ Σ_j μ_j q̇_j² + ½ qᵀΛq` — the physical kinetic plus strain energy
    /// ½ u̇ᵀMu̇ + ½ uᵀKu when Φ is mass-orthonormal, μ_j the period correction's modal masses
    /// of the last step ([`StateView::modal_masses`]; all 1 without one).
    ///
    /// # Errors
    /// [`StepError::WrongModel`] for a state of another model.
    pub fn modal_energy(&self, model: &Model<'_>) -> Result<Real, StepError> {
        self.check(model)?;
        let rho2 = self.law.first().copied().unwrap_or(0.0);
        let mut e = 0.0;
        let modes = self.q.iter().zip(self.v.iter()).zip(model.eigenvalues);
        for (j, ((&q, &v), &l)) in modes.enumerate() {
            let mu = model.mass_factor(j, rho2) as Real;
            e += 0.5 * mu * v * v + 0.5 * l * q * q;
        }
        Ok(e)
    }

    /// The modal masses μ_j the last step used ([`Model::period_correction`]), one per mode
    /// into `out`: all 1 without a period correction, at rest and after
    /// [`State::set_state`]. With them the modal force the step ended on is
    /// f_j = μ_j q̈_j + c_j q̇_j + λ_j q_j (c_j the step's damping; a whirl correction adds its
    /// stiffness times μ_j to λ_j), and the kinetic energy ½ μ_j q̇_j².
    ///
    /// # Errors
    /// [`StepError::WrongModel`] for a state of another model, [`StepError::StateLength`]
    /// unless `out` is r long (then nothing is written).
    pub fn modal_masses(&self, model: &Model<'_>, out: &mut [Real]) -> Result<(), StepError> {
        self.check(model)?;
        if out.len() != self.dims.modes {
            return Err(StepError::StateLength);
        }
        let rho2 = self.law.first().copied().unwrap_or(0.0);
        for (j, mu) in out.iter_mut().enumerate() {
            *mu = model.mass_factor(j, rho2) as Real;
        }
        Ok(())
    }
}
