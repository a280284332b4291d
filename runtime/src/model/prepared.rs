//! What every instance of a [`Model`] derives from it, built once into caller memory and
//! borrowed by every [`crate::State`]: the modal law's per-mode plan (`crate::law`) and the
//! network's weights widened to f32 in the batched layout (`crate::batch`).
//!
//! Layout of the words, f32 ([`Model::prepared_len`]):
//!
//! | words | what |
//! |---|---|
//! | [`PREPARED_HEADER_WORDS`] | a fixed mark and the model's CRC (two exact 16-bit halves) |
//! | 11 r | the modal law's plan: per mode λ, c and each correction's three coefficients (zeros for one the asset leaves out) |
//! | `batch::widened_len` (network only) | the widened weights (504 words for 7-16-16-3, 792 for 7-16-16-16-3) |
//!
//! A hundred instances of one model share one `Prepared`: the widened weights exist once,
//! where the GPU path also uploads them from.

use super::Model;
use crate::law;
use crate::{LoadError, Real};

/// Words at the start of a prepared model's storage: a mark and the model's CRC.
pub const PREPARED_HEADER_WORDS: usize = 4;

const MARK: usize = 0;
const CRC_LO: usize = 1;
const CRC_HI: usize = 2;
/// "DWP1" as f32 bits (a finite number), so that zeroed words carry no identity.
const MARK_VALUE: u32 = u32::from_le_bytes(*b"1PWD");

/// The per-model data every [`crate::State`] of a model borrows (module doc): a `Copy` view
/// of caller words, `Send + Sync`.
#[derive(Clone, Copy, Debug)]
pub struct Prepared<'p> {
    crc: u32,
    plan: &'p [Real],
    wide: &'p [Real],
}

/// Words of `model`'s law plan.
fn plan_len(model: &Model<'_>) -> usize {
    law::RECORD * model.mode_count()
}

/// Words of `model`'s widened network weights (0 without a network).
pub(crate) fn widened_len(model: &Model<'_>) -> usize {
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    if let Some(net) = model.net() {
        return crate::batch::widened_len(net);
    }
    let _ = model;
    0
}

impl Model<'_> {
    /// Words a [`Prepared`] of this model needs ([`Prepared::new`]): [`PREPARED_HEADER_WORDS`],
    /// 11 per mode for the modal law's plan, and the widened network weights.
    pub fn prepared_len(&self) -> usize {
        PREPARED_HEADER_WORDS + plan_len(self) + widened_len(self)
    }
}

impl<'p> Prepared<'p> {
    /// The view of words that [`Prepared::new`] wrote for `model`, with no check.
    #[cfg(feature = "alloc")]
    pub(crate) fn trusted(model: &Model<'_>, words: &'p [Real]) -> Self {
        let rest = words.get(PREPARED_HEADER_WORDS..).unwrap_or(&[]);
        let (plan, wide) = rest.split_at(plan_len(model).min(rest.len()));
        Self {
            crc: model.crc(),
            plan,
            wide,
        }
    }

    /// Builds `model`'s prepared data in the first [`Model::prepared_len`] words of `words`
    /// (any further words are left untouched). O(weights), once per model.
    ///
    /// # Errors
    /// [`LoadError::StorageTooSmall`] if `words` is shorter than [`Model::prepared_len`];
    /// nothing is written then.
    pub fn new(model: &Model<'_>, words: &'p mut [Real]) -> Result<Self, LoadError> {
        let words = words
            .get_mut(..model.prepared_len())
            .ok_or(LoadError::StorageTooSmall)?;
        let (head, rest) = words.split_at_mut(PREPARED_HEADER_WORDS);
        let (plan, wide) = rest.split_at_mut(plan_len(model));
        let crc = model.crc();
        head.fill(0.0);
        head[MARK] = Real::from_bits(MARK_VALUE);
        head[CRC_LO] = (crc & 0xFFFF) as Real;
        head[CRC_HI] = (crc >> 16) as Real;
        let terms = [
            model.deformation_damping(),
            model.period_correction(),
            model.whirl_correction(),
        ];
        law::write(model.eigenvalues(), model.damping(), terms, plan);
        #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
        if let Some(net) = model.net() {
            // `wide` is exactly `widened_len` long, so this cannot fail.
            let _ = crate::batch::widen_weights(net, wide);
        }
        let (plan, wide): (&'p [Real], &'p [Real]) = (plan, wide);
        Ok(Self { crc, plan, wide })
    }

    /// The prepared data a previous [`Prepared::new`] of `model` left in `words`, viewed again
    /// in O(1): only the mark and the CRC are checked, not the widened values. For a caller
    /// that keeps the words and re-wraps them per call (a C ABI, say). Words changed behind
    /// the runtime's back give wrong (never out-of-bounds) results.
    ///
    /// # Errors
    /// [`LoadError::StorageTooSmall`] if `words` is shorter than [`Model::prepared_len`],
    /// [`LoadError::WrongPrepared`] if they were not prepared for `model`.
    pub fn attach(model: &Model<'_>, words: &'p [Real]) -> Result<Self, LoadError> {
        let words = words
            .get(..model.prepared_len())
            .ok_or(LoadError::StorageTooSmall)?;
        let (head, rest) = words.split_at(PREPARED_HEADER_WORDS);
        let (plan, wide) = rest.split_at(plan_len(model));
        let half =
            |x: Real| ((0.0..=65535.0).contains(&x) && (x as u32) as Real == x).then_some(x as u32);
        let crc = match (half(head[CRC_LO]), half(head[CRC_HI])) {
            (Some(lo), Some(hi)) => lo | hi << 16,
            _ => return Err(LoadError::WrongPrepared),
        };
        if head[MARK].to_bits() != MARK_VALUE || crc != model.crc() {
            return Err(LoadError::WrongPrepared);
        }
        Ok(Self { crc, plan, wide })
    }

    /// The CRC of the model this was prepared for ([`Model::crc`]).
    pub fn model_crc(&self) -> u32 {
        self.crc
    }

    /// Whether this was prepared for `model`.
    pub(crate) fn belongs_to(&self, model: &Model<'_>) -> bool {
        self.crc == model.crc()
            && self.plan.len() == plan_len(model)
            && self.wide.len() == widened_len(model)
    }

    /// The modal law's per-mode plan.
    pub(crate) fn plan(&self) -> law::Plan<'p> {
        law::Plan::new(self.plan)
    }

    /// The widened network weights (empty without a network).
    #[cfg_attr(
        not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")),
        allow(dead_code)
    )]
    pub(crate) fn wide(&self) -> &'p [Real] {
        self.wide
    }
}
