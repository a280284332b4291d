//! Heap-owning forms of [`Model`], [`Prepared`] and [`State`] for hosts with an allocator
//! (feature `alloc`).

use alloc::vec;
use alloc::vec::Vec;

use super::format::{self, Layout};
use super::render::RenderBound;
use super::state::{LAW_WORDS, STATE_HEADER_WORDS, StateDims};
use super::{Model, Prepared, State, copy_aligned};
use crate::{LoadError, Real};

/// A validated model that owns a 16-byte-aligned copy of its asset bytes and its
/// [`Prepared`] words.
#[derive(Clone, Debug)]
pub struct OwnedModel {
    /// The prepared words ([`Prepared::new`] of the model), shared by every state.
    prepared: Vec<Real>,
    /// The copy, at `start..start + len` of `buf` (the first aligned offset).
    buf: Vec<u8>,
    start: usize,
    len: usize,
    layout: Layout,
    row_bound: Real,
    render_bound: RenderBound,
}

impl OwnedModel {
    /// Copies `bytes` once into aligned heap memory and validates them as
    /// [`Model::from_bytes`] does.
    ///
    /// # Errors
    /// As [`Model::from_bytes`] (never [`LoadError::Misaligned`]).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, LoadError> {
        let mut buf = vec![0u8; bytes.len() + format::SECTION_ALIGN - 1];
        let start = buf.as_ptr().align_offset(format::SECTION_ALIGN);
        copy_aligned(bytes, &mut buf)?;
        let copy = buf
            .get(start..start + bytes.len())
            .ok_or(LoadError::Truncated)?;
        let (model, layout) = Model::load(copy)?;
        let (row_bound, render_bound) = (model.row_bound, model.render_bound);
        let mut prepared = vec![0.0; model.prepared_len()];
        Prepared::new(&model, &mut prepared)?;
        Ok(Self {
            prepared,
            len: bytes.len(),
            buf,
            start,
            layout,
            row_bound,
            render_bound,
        })
    }

    /// The model, borrowed from this value's bytes (validated once, in
    /// [`OwnedModel::from_bytes`]; this only re-slices them).
    pub fn model(&self) -> Model<'_> {
        let bytes = self
            .buf
            .get(self.start..self.start + self.len)
            .unwrap_or(&[]);
        let mut model = Model::bind(bytes, &self.layout);
        model.row_bound = self.row_bound;
        model.render_bound = self.render_bound;
        model
    }

    /// The model's prepared data, borrowed from this value's words (built once, in
    /// [`OwnedModel::from_bytes`]).
    pub fn prepared(&self) -> Prepared<'_> {
        Prepared::trusted(&self.model(), &self.prepared)
    }
}

/// A state that owns its storage.
#[derive(Clone, Debug)]
pub struct OwnedState {
    words: Vec<Real>,
    dims: StateDims,
}

impl OwnedState {
    /// A state of `model` at rest, in a heap buffer of [`Model::state_len`] words.
    ///
    /// # Errors
    /// As [`State::new`].
    pub fn new(model: &Model<'_>, prepared: &Prepared<'_>) -> Result<Self, LoadError> {
        let mut words = vec![0.0; model.state_len()];
        let dims = State::new(model, prepared, &mut words)?.dims;
        Ok(Self { words, dims })
    }

    /// The state, as the last step left it, borrowing `prepared` (a step refuses it as
    /// another model's if `prepared` is not its model's).
    pub fn state<'a>(&'a mut self, prepared: &Prepared<'a>) -> State<'a> {
        // `words` was sized for `dims` in `new` and is never resized.
        State::view(self.dims, *prepared, &mut self.words)
    }

    /// `len` words from `at` of the state's storage (the layout of [`State`]).
    fn words(&self, at: usize, len: usize) -> &[Real] {
        self.words.get(at..at + len).unwrap_or(&[])
    }

    /// Modal coordinates q (r).
    pub fn q(&self) -> &[Real] {
        self.words(STATE_HEADER_WORDS, self.dims.modes)
    }

    /// Modal velocities q̇ (r).
    pub fn velocities(&self) -> &[Real] {
        self.words(STATE_HEADER_WORDS + self.dims.modes, self.dims.modes)
    }

    /// Modal accelerations q̈ (r).
    pub fn accelerations(&self) -> &[Real] {
        self.words(STATE_HEADER_WORDS + 2 * self.dims.modes, self.dims.modes)
    }

    /// ũ of every stored node after the last step (3 each), kept with warping or a network;
    /// empty otherwise ([`State::linear_displacements`]).
    pub fn linear_displacements(&self) -> &[Real] {
        let len = if self.dims.keep_u {
            3 * self.dims.stored
        } else {
            0
        };
        self.words(STATE_HEADER_WORDS + 3 * self.dims.modes + LAW_WORDS, len)
    }

    /// The state's size in bytes.
    pub fn bytes(&self) -> usize {
        core::mem::size_of_val(self.words.as_slice())
    }
}
