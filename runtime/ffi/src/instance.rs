//! The memory of a `DwState` and of a `DwPrepared`, and the calls that write them: where a
//! state's runtime words are and which prepared words ([`Prepared`]: the widened network
//! weights) they borrow, found again in O(1) at every call.
//!
//! | memory | bytes | written by |
//! |---|---|---|
//! | inline `DwState` | the runtime's state ([`Model::state_len`] f32), then the model's prepared words ([`Model::prepared_len`] f32), the instance's own copy | [`dw_state_init`] |
//! | shared `DwState` | a 16-byte head (the tag `DWSHARE1`, the address of its `DwPrepared`), then the runtime's state | [`dw_shared_state_init`] |
//! | `DwPrepared` | a 16-byte head (the tag `DWPREP01`, its word count), then the prepared words | [`dw_prepared_init`] |
//!
//! The first 8 bytes tell the two kinds of state apart. An inline state starts with the
//! runtime's header, whose first word is the low half of the model's CRC, an integer below
//! 65536 stored as an f32; the shared tag's first 4 bytes, read as an f32, are about 216 413.
//! A shared state stores its prepared's address and nothing else of it, so any number of
//! states (on any threads) read one prepared, which must outlive them unchanged.

use crate::{
    ALIGN, DW_E_NULL, DW_E_OVERLAP, DW_E_STORAGE_MISALIGNED, DwModel, load_code, model_at, overlap,
    result, span, step_code,
};
use core::ops::Range;
use deepwarp_runtime::model::STATE_HEADER_WORDS;
use deepwarp_runtime::{LoadError, Model, Prepared, Real, State, StateView, StepError};

/// Opaque to C: one instance's memory ([`dw_state_size`] or [`dw_shared_state_size`] bytes),
/// written only by the library.
#[repr(C, align(16))]
#[derive(Debug)]
pub struct DwState {
    _words: [Real; 0],
}

/// Opaque to C: what every instance of a model shares ([`dw_prepared_size`] bytes), written
/// once by [`dw_prepared_init`], then only read.
#[repr(C, align(16))]
#[derive(Debug)]
pub struct DwPrepared {
    _words: [Real; 0],
}

/// The first 8 bytes of a shared state.
const SHARED_TAG: u64 = u64::from_le_bytes(*b"DWSHARE1");
/// The first 8 bytes of a `DwPrepared`.
const PREPARED_TAG: u64 = u64::from_le_bytes(*b"DWPREP01");

// A shared state's first word, read as an inline state's (the CRC's low half), is no integer
// below 65536, so a shared state is never taken for an inline one.
const _: () = assert!(f32::from_bits(SHARED_TAG as u32) > 65535.0);

/// The head of a shared state; the runtime's state words follow it.
#[repr(C, align(16))]
struct SharedHead {
    tag: u64,
    prepared: *const DwPrepared,
}

/// The head of a `DwPrepared`; the prepared words follow it.
#[repr(C, align(16))]
struct PreparedHead {
    tag: u64,
    words: u64,
}

/// Bytes of either head (a multiple of [`ALIGN`], so the words after it stay aligned).
const HEAD: usize = 16;
const _: () = assert!(size_of::<SharedHead>() == HEAD && size_of::<PreparedHead>() == HEAD);

/// Words of an inline `DwState`: the runtime's state, then the model's prepared words.
fn inline_len(m: &Model<'_>) -> usize {
    m.state_len() + m.prepared_len()
}

/// Bytes of a shared `DwState`.
fn shared_bytes(m: &Model<'_>) -> usize {
    HEAD + m.state_len() * size_of::<Real>()
}

/// Bytes of a `DwPrepared`.
fn prepared_bytes(m: &Model<'_>) -> usize {
    HEAD + m.prepared_len() * size_of::<Real>()
}

/// A state's memory, resolved for one call: where its runtime words and its prepared words
/// are, and the bytes the call's other buffers must keep apart from.
#[derive(Debug)]
pub(crate) struct Instance {
    /// Every byte of the `DwState`.
    pub bytes: Range<usize>,
    /// Bytes of the `DwPrepared` a shared state reads (empty for an inline state, whose
    /// prepared words lie inside [`Self::bytes`]).
    pub prepared: Range<usize>,
    /// [`Model::state_len`] words of the runtime's state.
    words: *mut Real,
    /// [`Model::prepared_len`] prepared words, apart from `words`.
    prepared_words: *const Real,
}

/// The prepared words of the `DwPrepared` at `p` for `m`, and its bytes: `p` non-NULL,
/// aligned, its head written by [`dw_prepared_init`] for a model with `m`'s word count (the
/// CRC is [`Prepared::attach`]'s to check).
///
/// # Safety
/// `p` is NULL or points at 16 readable bytes, and at [`dw_prepared_size`] of them if its
/// head says it is a prepared of `m`'s size.
unsafe fn prepared_at(
    m: &Model<'_>,
    p: *const DwPrepared,
) -> Result<(*const Real, Range<usize>), i32> {
    if p.is_null() {
        return Err(DW_E_NULL);
    }
    if !(p as usize).is_multiple_of(ALIGN) {
        return Err(DW_E_STORAGE_MISALIGNED);
    }
    // SAFETY: 16 aligned readable bytes (the caller's contract); both fields are integers,
    // valid for any bits.
    let head = unsafe { p.cast::<PreparedHead>().read() };
    if head.tag != PREPARED_TAG || head.words != m.prepared_len() as u64 {
        return Err(load_code(LoadError::WrongPrepared));
    }
    // SAFETY: a prepared of m's size is dw_prepared_size(m) bytes, the words after the head.
    let words = unsafe { p.cast::<u8>().add(HEAD) }.cast::<Real>();
    Ok((words, span(p.cast::<u8>(), prepared_bytes(m))))
}

/// Checks that the runtime's state words at `words` carry `m`'s CRC.
///
/// # Safety
/// `words` points at [`STATE_HEADER_WORDS`] readable, aligned f32.
unsafe fn check_header(m: &Model<'_>, words: *const Real) -> Result<(), i32> {
    // SAFETY: the caller's contract.
    let head = unsafe { core::slice::from_raw_parts(words, STATE_HEADER_WORDS) };
    match State::header_crc(head) {
        Some(crc) if crc == m.crc() => Ok(()),
        Some(_) => Err(step_code(StepError::WrongModel)),
        None => Err(load_code(LoadError::BadState)),
    }
}

/// The instance at `state` for `m`: non-NULL, aligned, its runtime header carrying `m`'s
/// CRC (which fixes its length), and for a shared state its `DwPrepared` one of `m`'s size,
/// apart from the state.
///
/// # Safety
/// `state` is NULL or memory that [`dw_state_init`] or [`dw_shared_state_init`] wrote (for
/// any model), and a shared state's `DwPrepared` is still alive.
pub(crate) unsafe fn instance(m: &Model<'_>, state: *const DwState) -> Result<Instance, i32> {
    if state.is_null() {
        return Err(DW_E_NULL);
    }
    if !(state as usize).is_multiple_of(ALIGN) {
        return Err(DW_E_STORAGE_MISALIGNED);
    }
    // SAFETY: either kind of state is at least 16 aligned bytes (the caller's contract).
    let tag = unsafe { state.cast::<u64>().read() };
    if tag != SHARED_TAG {
        let words = state.cast::<Real>().cast_mut();
        // SAFETY: an inline state starts with the runtime's header.
        unsafe { check_header(m, words) }?;
        return Ok(Instance {
            bytes: span(words.cast_const(), inline_len(m)),
            prepared: 0..0,
            words,
            // SAFETY: the CRC says this is inline_len(m) words: the prepared words follow
            // the state's.
            prepared_words: unsafe { words.add(m.state_len()) },
        });
    }
    // SAFETY: a shared state: its head, then the runtime's state words.
    let (head, words) = unsafe {
        (
            state.cast::<SharedHead>().read(),
            state.cast::<u8>().add(HEAD).cast::<Real>().cast_mut(),
        )
    };
    // SAFETY: the runtime's header follows the head.
    unsafe { check_header(m, words) }?;
    // SAFETY: dw_shared_state_init stored the address of a live DwPrepared (the caller's
    // contract); a head that no longer points at one is refused.
    let (prepared_words, prepared) = unsafe { prepared_at(m, head.prepared) }.map_err(|e| {
        if e == DW_E_NULL || e == DW_E_STORAGE_MISALIGNED {
            load_code(LoadError::BadState)
        } else {
            e
        }
    })?;
    let bytes = span(state.cast::<u8>(), shared_bytes(m));
    if overlap(&bytes, &prepared) {
        return Err(DW_E_OVERLAP);
    }
    Ok(Instance {
        bytes,
        prepared,
        words,
        prepared_words,
    })
}

impl Instance {
    /// The runtime's state, re-wrapped in O(1) over its prepared words.
    ///
    /// # Safety
    /// `self` comes from [`instance`] for `m`; nothing else reads or writes the state's
    /// words while the result lives, and nothing writes the prepared words.
    pub(crate) unsafe fn state<'s>(&self, m: &Model<'_>) -> Result<State<'s>, i32> {
        // SAFETY: `instance` checked the lengths (the CRC fixes them) and that the two
        // ranges are apart; exclusive use is the caller's contract.
        let (words, prepared) = unsafe {
            (
                core::slice::from_raw_parts_mut(self.words, m.state_len()),
                core::slice::from_raw_parts(self.prepared_words, m.prepared_len()),
            )
        };
        let prepared = Prepared::attach(m, prepared).map_err(load_code)?;
        State::attach(m, &prepared, words).map_err(load_code)
    }

    /// A read-only view of the runtime's state words (the prepared words are not read).
    ///
    /// # Safety
    /// `self` comes from [`instance`] for `m`; nothing writes the state's words while the
    /// result lives.
    pub(crate) unsafe fn view<'s>(&self, m: &Model<'_>) -> Result<StateView<'s>, i32> {
        // SAFETY: as in `state`, read only.
        let words = unsafe { core::slice::from_raw_parts(self.words, m.state_len()) };
        StateView::attach(m, words).map_err(load_code)
    }
}

/// The bytes one inline `DwState` of `model` needs (16-byte aligned): its runtime state and
/// its own copy of the prepared words; 0 for a NULL or uninitialised model.
///
/// # Safety
/// `model` is NULL or points at [`crate::dw_model_size`] readable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_state_size(model: *const DwModel) -> usize {
    // SAFETY: forwarded contract.
    unsafe { model_at(model) }.map_or(0, |m| inline_len(m) * size_of::<Real>())
}

/// Puts the inline instance in `state[..state_size]` at rest for `model`.
///
/// # Safety
/// `model` as for [`dw_state_size`]; `state` is NULL or points at `state_size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_state_init(
    model: *const DwModel,
    state: *mut DwState,
    state_size: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        if state.is_null() {
            return Err(DW_E_NULL);
        }
        if !(state as usize).is_multiple_of(ALIGN) {
            return Err(DW_E_STORAGE_MISALIGNED);
        }
        let words = inline_len(m);
        if state_size < words * size_of::<Real>() {
            return Err(load_code(LoadError::StorageTooSmall));
        }
        if overlap(
            &span(state, state_size),
            &span(m.bytes().as_ptr(), m.bytes().len()),
        ) || overlap(&span(state, state_size), &span(model, 1))
        {
            return Err(DW_E_OVERLAP);
        }
        let p = state.cast::<Real>();
        // SAFETY: `state` points at ≥ 4 · words writable bytes, aligned for f32 and apart
        // from the model and its asset; zeroing first makes every word an initialised f32.
        let storage = unsafe {
            core::ptr::write_bytes(p, 0, words);
            core::slice::from_raw_parts_mut(p, words)
        };
        let (head, tail) = storage.split_at_mut(m.state_len());
        let prepared = Prepared::new(m, tail).map_err(load_code)?;
        State::new(m, &prepared, head)
            .map(|_| ())
            .map_err(load_code)
    })())
}

/// The bytes one `DwPrepared` of `model` needs (16-byte aligned); 0 for a NULL or
/// uninitialised model.
///
/// # Safety
/// `model` as for [`dw_state_size`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_prepared_size(model: *const DwModel) -> usize {
    // SAFETY: forwarded contract.
    unsafe { model_at(model) }.map_or(0, prepared_bytes)
}

/// Builds what every instance of `model` shares (the network's weights widened to f32) into
/// `prepared[..size]`, once: O(weights). On error `prepared` is left as it was.
///
/// # Safety
/// `model` as for [`dw_state_size`]; `prepared` is NULL or points at `size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_prepared_init(
    model: *const DwModel,
    prepared: *mut DwPrepared,
    size: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        if prepared.is_null() {
            return Err(DW_E_NULL);
        }
        if !(prepared as usize).is_multiple_of(ALIGN) {
            return Err(DW_E_STORAGE_MISALIGNED);
        }
        if size < prepared_bytes(m) {
            return Err(load_code(LoadError::StorageTooSmall));
        }
        let mine = span(prepared.cast::<u8>().cast_const(), size);
        if overlap(&mine, &span(m.bytes().as_ptr(), m.bytes().len()))
            || overlap(&mine, &span(model, 1))
        {
            return Err(DW_E_OVERLAP);
        }
        let len = m.prepared_len();
        // SAFETY: `prepared` points at ≥ HEAD + 4 · len writable bytes, 16-byte aligned and
        // apart from the model and its asset; zeroing first makes every word an initialised
        // f32.
        let words = unsafe {
            let p = prepared.cast::<u8>().add(HEAD).cast::<Real>();
            core::ptr::write_bytes(p, 0, len);
            core::slice::from_raw_parts_mut(p, len)
        };
        Prepared::new(m, words).map_err(load_code)?;
        // SAFETY: the head's 16 aligned writable bytes, written last so that memory holding
        // a head always holds the words it describes.
        unsafe {
            prepared.cast::<PreparedHead>().write(PreparedHead {
                tag: PREPARED_TAG,
                words: len as u64,
            })
        };
        Ok(())
    })())
}

/// The bytes one `DwState` of `model` made against a shared `DwPrepared` needs (16-byte
/// aligned); 0 for a NULL or uninitialised model.
///
/// # Safety
/// `model` as for [`dw_state_size`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_shared_state_size(model: *const DwModel) -> usize {
    // SAFETY: forwarded contract.
    unsafe { model_at(model) }.map_or(0, shared_bytes)
}

/// Puts the instance in `state[..state_size]` at rest for `model`, borrowing `prepared`
/// (which [`dw_prepared_init`] wrote for `model`, and which must outlive the state
/// unchanged). Every call taking a `DwState` then works on it as on an inline one. On error
/// `state` is left as it was.
///
/// # Safety
/// `model` as for [`dw_state_size`]; `prepared` is NULL or points at [`dw_prepared_size`]
/// readable bytes that stay alive and unchanged while the state is used; `state` is NULL or
/// points at `state_size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_shared_state_init(
    model: *const DwModel,
    prepared: *const DwPrepared,
    state: *mut DwState,
    state_size: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        if state.is_null() || prepared.is_null() {
            return Err(DW_E_NULL);
        }
        if !(state as usize).is_multiple_of(ALIGN) {
            return Err(DW_E_STORAGE_MISALIGNED);
        }
        // SAFETY: forwarded contract.
        let (words, prepared_span) = unsafe { prepared_at(m, prepared) }?;
        if state_size < shared_bytes(m) {
            return Err(load_code(LoadError::StorageTooSmall));
        }
        let mine = span(state.cast::<u8>().cast_const(), state_size);
        if overlap(&mine, &span(m.bytes().as_ptr(), m.bytes().len()))
            || overlap(&mine, &span(model, 1))
            || overlap(&mine, &prepared_span)
        {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: prepared_at checked the word count; the words are read only.
        let words = unsafe { core::slice::from_raw_parts(words, m.prepared_len()) };
        let shared = Prepared::attach(m, words).map_err(load_code)?;
        let len = m.state_len();
        // SAFETY: `state` points at ≥ HEAD + 4 · len writable bytes, 16-byte aligned and apart
        // from the model, its asset and the prepared; zeroing first makes every word an
        // initialised f32.
        let storage = unsafe {
            let p = state.cast::<u8>().add(HEAD).cast::<Real>();
            core::ptr::write_bytes(p, 0, len);
            core::slice::from_raw_parts_mut(p, len)
        };
        State::new(m, &shared, storage).map_err(load_code)?;
        // SAFETY: the head's 16 aligned writable bytes.
        unsafe {
            state.cast::<SharedHead>().write(SharedHead {
                tag: SHARED_TAG,
                prepared,
            })
        };
        Ok(())
    })())
}
