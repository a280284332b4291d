//! The return codes of the C ABI: 0 for success, one negative code per runtime error
//! variant, and the boundary's own. `include/deepwarp.h` `#define`s the same values (a test
//! reads the header and checks each).

use core::ffi::CStr;
use deepwarp_runtime::{LoadError, StepError};

/// Success.
pub const DW_OK: i32 = 0;
/// `LoadError::Truncated`: asset is truncated.
pub const DW_E_TRUNCATED: i32 = -1;
/// `LoadError::TrailingBytes`: asset has trailing bytes.
pub const DW_E_TRAILING_BYTES: i32 = -2;
/// `LoadError::BadMagic`: not a DeepWarp asset (bad magic).
pub const DW_E_BAD_MAGIC: i32 = -3;
/// `LoadError::UnsupportedVersion`: asset format version is not supported.
pub const DW_E_UNSUPPORTED_VERSION: i32 = -4;
/// `LoadError::ChecksumMismatch`: asset checksum mismatch (corrupted).
pub const DW_E_CHECKSUM_MISMATCH: i32 = -5;
/// `LoadError::BadHeader`: asset header is malformed.
pub const DW_E_BAD_HEADER: i32 = -6;
/// `LoadError::UnsupportedFlags`: asset uses unknown feature flags.
pub const DW_E_UNSUPPORTED_FLAGS: i32 = -7;
/// `LoadError::FeatureDisabled`: asset needs a runtime feature this build left out.
pub const DW_E_FEATURE_DISABLED: i32 = -8;
/// `LoadError::BadCounts`: asset counts are inconsistent.
pub const DW_E_BAD_COUNTS: i32 = -9;
/// `LoadError::StorageTooSmall`: state storage is too small.
pub const DW_E_STORAGE_TOO_SMALL: i32 = -10;
/// `LoadError::IndexOutOfRange`: index out of range in an asset section.
pub const DW_E_INDEX_OUT_OF_RANGE: i32 = -11;
/// `LoadError::NonFinite`: non-finite value in an asset section.
pub const DW_E_NON_FINITE: i32 = -12;
/// `LoadError::Negative`: negative value in an asset section.
pub const DW_E_NEGATIVE: i32 = -13;
/// `LoadError::BadStencil`: gradient stencil is malformed.
pub const DW_E_BAD_STENCIL: i32 = -14;
/// `LoadError::BadNetwork`: embedded correction network is invalid.
pub const DW_E_BAD_NETWORK: i32 = -15;
/// `LoadError::Misaligned`: asset bytes are not 16-byte aligned.
pub const DW_E_MISALIGNED: i32 = -16;
/// `LoadError::BadSectionTable`: asset section table is inconsistent.
pub const DW_E_BAD_SECTION_TABLE: i32 = -17;
/// `LoadError::UnsupportedSection`: asset section kind is not supported.
pub const DW_E_UNSUPPORTED_SECTION: i32 = -18;
/// `LoadError::MissingSection`: asset lacks a section it needs.
pub const DW_E_MISSING_SECTION: i32 = -19;
/// `LoadError::UnsupportedPrecision`: asset mode-row precision is not supported.
pub const DW_E_UNSUPPORTED_PRECISION: i32 = -20;
/// `LoadError::BadState`: state memory does not hold a state (not initialised, or overwritten).
pub const DW_E_BAD_STATE: i32 = -21;
/// `LoadError::BigEndianTarget`: assets are borrowed in place only on little-endian targets.
pub const DW_E_BIG_ENDIAN_TARGET: i32 = -22;
/// `LoadError::WeightSum`: a render vertex's weights do not sum to 1.
pub const DW_E_WEIGHT_SUM: i32 = -23;
/// `LoadError::WrongPrepared`: prepared data was built for another model.
pub const DW_E_WRONG_PREPARED: i32 = -24;
/// `StepError::BadTimeStep`: time step must be finite and positive.
pub const DW_E_BAD_TIME_STEP: i32 = -32;
/// `StepError::NonFiniteLoad`: load is not finite.
pub const DW_E_NON_FINITE_LOAD: i32 = -33;
/// `StepError::ZeroDirection`: uniform field direction has zero length.
pub const DW_E_ZERO_DIRECTION: i32 = -34;
/// `StepError::ZeroAxis`: circular field axis has zero length.
pub const DW_E_ZERO_AXIS: i32 = -35;
/// `StepError::ForceLength`: node force length is not 0 or 3 x stored nodes.
pub const DW_E_FORCE_LENGTH: i32 = -36;
/// `StepError::OutputLength`: displacement length is not 3 x output nodes.
pub const DW_E_OUTPUT_LENGTH: i32 = -37;
/// `StepError::StateLength`: state length is not the mode count.
pub const DW_E_STATE_LENGTH: i32 = -38;
/// `StepError::Overflow`: step result overflows f32.
pub const DW_E_OVERFLOW: i32 = -39;
/// `StepError::WrongModel`: state belongs to another model.
pub const DW_E_WRONG_MODEL: i32 = -40;
/// `StepError::Stride`: vertex stride is below 3 floats.
pub const DW_E_STRIDE: i32 = -41;
/// `StepError::PositionsLength`: positions buffer is too short for its vertices.
pub const DW_E_POSITIONS_LENGTH: i32 = -42;
/// `StepError::NoRenderMesh`: the model has no render mesh.
pub const DW_E_NO_RENDER_MESH: i32 = -43;
/// `StepError::NodeRange`: node range reversed, out of bounds or not matching its buffer.
pub const DW_E_NODE_RANGE: i32 = -44;
/// `StepError::ForceModes`: modal force length is not the mode count.
pub const DW_E_FORCE_MODES: i32 = -45;
/// The boundary: a required pointer is NULL.
pub const DW_E_NULL: i32 = -64;
/// The boundary: model, prepared or state memory not 16-byte aligned, or a float or u32
/// buffer not 4-byte aligned.
pub const DW_E_STORAGE_MISALIGNED: i32 = -65;
/// The boundary: model memory was not written by dw_model_init.
pub const DW_E_NOT_INITIALIZED: i32 = -66;
/// The boundary: a count or length does not match the model.
pub const DW_E_LENGTH: i32 = -67;
/// The boundary: a buffer the call writes overlaps another it is given.
pub const DW_E_OVERLAP: i32 = -68;
/// The boundary: an error this ABI version has no code for.
pub const DW_E_UNKNOWN: i32 = -127;

/// Every code with its name (after `DW_E_`, or `OK`) and description.
pub const CODES: &[(&str, i32, &CStr)] = &[
    ("DW_OK", DW_OK, c"success"),
    ("DW_E_TRUNCATED", DW_E_TRUNCATED, c"asset is truncated"),
    (
        "DW_E_TRAILING_BYTES",
        DW_E_TRAILING_BYTES,
        c"asset has trailing bytes",
    ),
    (
        "DW_E_BAD_MAGIC",
        DW_E_BAD_MAGIC,
        c"not a DeepWarp asset (bad magic)",
    ),
    (
        "DW_E_UNSUPPORTED_VERSION",
        DW_E_UNSUPPORTED_VERSION,
        c"asset format version is not supported",
    ),
    (
        "DW_E_CHECKSUM_MISMATCH",
        DW_E_CHECKSUM_MISMATCH,
        c"asset checksum mismatch (corrupted)",
    ),
    (
        "DW_E_BAD_HEADER",
        DW_E_BAD_HEADER,
        c"asset header is malformed",
    ),
    (
        "DW_E_UNSUPPORTED_FLAGS",
        DW_E_UNSUPPORTED_FLAGS,
        c"asset uses unknown feature flags",
    ),
    (
        "DW_E_FEATURE_DISABLED",
        DW_E_FEATURE_DISABLED,
        c"asset needs a runtime feature this build left out",
    ),
    (
        "DW_E_BAD_COUNTS",
        DW_E_BAD_COUNTS,
        c"asset counts are inconsistent",
    ),
    (
        "DW_E_STORAGE_TOO_SMALL",
        DW_E_STORAGE_TOO_SMALL,
        c"state storage is too small",
    ),
    (
        "DW_E_INDEX_OUT_OF_RANGE",
        DW_E_INDEX_OUT_OF_RANGE,
        c"index out of range in an asset section",
    ),
    (
        "DW_E_NON_FINITE",
        DW_E_NON_FINITE,
        c"non-finite value in an asset section",
    ),
    (
        "DW_E_NEGATIVE",
        DW_E_NEGATIVE,
        c"negative value in an asset section",
    ),
    (
        "DW_E_BAD_STENCIL",
        DW_E_BAD_STENCIL,
        c"gradient stencil is malformed",
    ),
    (
        "DW_E_BAD_NETWORK",
        DW_E_BAD_NETWORK,
        c"embedded correction network is invalid",
    ),
    (
        "DW_E_MISALIGNED",
        DW_E_MISALIGNED,
        c"asset bytes are not 16-byte aligned",
    ),
    (
        "DW_E_BAD_SECTION_TABLE",
        DW_E_BAD_SECTION_TABLE,
        c"asset section table is inconsistent",
    ),
    (
        "DW_E_UNSUPPORTED_SECTION",
        DW_E_UNSUPPORTED_SECTION,
        c"asset section kind is not supported",
    ),
    (
        "DW_E_MISSING_SECTION",
        DW_E_MISSING_SECTION,
        c"asset lacks a section it needs",
    ),
    (
        "DW_E_UNSUPPORTED_PRECISION",
        DW_E_UNSUPPORTED_PRECISION,
        c"asset mode-row precision is not supported",
    ),
    (
        "DW_E_BAD_STATE",
        DW_E_BAD_STATE,
        c"state memory does not hold a state (not initialised, or overwritten)",
    ),
    (
        "DW_E_BIG_ENDIAN_TARGET",
        DW_E_BIG_ENDIAN_TARGET,
        c"assets are borrowed in place only on little-endian targets",
    ),
    (
        "DW_E_WEIGHT_SUM",
        DW_E_WEIGHT_SUM,
        c"render-mesh weights of a vertex do not sum to 1",
    ),
    (
        "DW_E_WRONG_PREPARED",
        DW_E_WRONG_PREPARED,
        c"prepared data was built for another model",
    ),
    (
        "DW_E_BAD_TIME_STEP",
        DW_E_BAD_TIME_STEP,
        c"time step must be finite and positive",
    ),
    (
        "DW_E_NON_FINITE_LOAD",
        DW_E_NON_FINITE_LOAD,
        c"load is not finite",
    ),
    (
        "DW_E_ZERO_DIRECTION",
        DW_E_ZERO_DIRECTION,
        c"uniform field direction has zero length",
    ),
    (
        "DW_E_ZERO_AXIS",
        DW_E_ZERO_AXIS,
        c"circular field axis has zero length",
    ),
    (
        "DW_E_FORCE_LENGTH",
        DW_E_FORCE_LENGTH,
        c"node force length is not 0 or 3 x stored nodes",
    ),
    (
        "DW_E_OUTPUT_LENGTH",
        DW_E_OUTPUT_LENGTH,
        c"displacement length is not 3 x output nodes",
    ),
    (
        "DW_E_STATE_LENGTH",
        DW_E_STATE_LENGTH,
        c"state length is not the mode count",
    ),
    ("DW_E_OVERFLOW", DW_E_OVERFLOW, c"step result overflows f32"),
    (
        "DW_E_WRONG_MODEL",
        DW_E_WRONG_MODEL,
        c"state belongs to another model",
    ),
    (
        "DW_E_STRIDE",
        DW_E_STRIDE,
        c"vertex stride is below 3 floats",
    ),
    (
        "DW_E_POSITIONS_LENGTH",
        DW_E_POSITIONS_LENGTH,
        c"positions buffer is too short for its vertices",
    ),
    (
        "DW_E_NO_RENDER_MESH",
        DW_E_NO_RENDER_MESH,
        c"the model has no render mesh",
    ),
    (
        "DW_E_NODE_RANGE",
        DW_E_NODE_RANGE,
        c"node range reversed, out of bounds or not matching its buffer",
    ),
    (
        "DW_E_FORCE_MODES",
        DW_E_FORCE_MODES,
        c"modal force length is not the mode count",
    ),
    ("DW_E_NULL", DW_E_NULL, c"a required pointer is NULL"),
    (
        "DW_E_STORAGE_MISALIGNED",
        DW_E_STORAGE_MISALIGNED,
        c"model, prepared or state memory not 16-byte aligned, or a float or u32 buffer not 4-byte aligned",
    ),
    (
        "DW_E_NOT_INITIALIZED",
        DW_E_NOT_INITIALIZED,
        c"model memory was not written by dw_model_init",
    ),
    (
        "DW_E_LENGTH",
        DW_E_LENGTH,
        c"a count or length does not match the model",
    ),
    (
        "DW_E_OVERLAP",
        DW_E_OVERLAP,
        c"a buffer the call writes overlaps another it is given",
    ),
    (
        "DW_E_UNKNOWN",
        DW_E_UNKNOWN,
        c"an error this ABI version has no code for",
    ),
];

/// The code of a load error.
pub(crate) fn load_code(e: LoadError) -> i32 {
    match e {
        LoadError::Truncated => DW_E_TRUNCATED,
        LoadError::TrailingBytes => DW_E_TRAILING_BYTES,
        LoadError::BadMagic => DW_E_BAD_MAGIC,
        LoadError::UnsupportedVersion(_) => DW_E_UNSUPPORTED_VERSION,
        LoadError::ChecksumMismatch => DW_E_CHECKSUM_MISMATCH,
        LoadError::BadHeader => DW_E_BAD_HEADER,
        LoadError::UnsupportedFlags(_) => DW_E_UNSUPPORTED_FLAGS,
        LoadError::FeatureDisabled => DW_E_FEATURE_DISABLED,
        LoadError::BadCounts => DW_E_BAD_COUNTS,
        LoadError::StorageTooSmall => DW_E_STORAGE_TOO_SMALL,
        LoadError::IndexOutOfRange(_) => DW_E_INDEX_OUT_OF_RANGE,
        LoadError::NonFinite(_) => DW_E_NON_FINITE,
        LoadError::Negative(_) => DW_E_NEGATIVE,
        LoadError::BadStencil => DW_E_BAD_STENCIL,
        LoadError::BadNetwork => DW_E_BAD_NETWORK,
        LoadError::Misaligned => DW_E_MISALIGNED,
        LoadError::BadSectionTable => DW_E_BAD_SECTION_TABLE,
        LoadError::UnsupportedSection(_) => DW_E_UNSUPPORTED_SECTION,
        LoadError::MissingSection(_) => DW_E_MISSING_SECTION,
        LoadError::UnsupportedPrecision(_) => DW_E_UNSUPPORTED_PRECISION,
        LoadError::BadState => DW_E_BAD_STATE,
        LoadError::BigEndianTarget => DW_E_BIG_ENDIAN_TARGET,
        LoadError::WeightSum => DW_E_WEIGHT_SUM,
        LoadError::WrongPrepared => DW_E_WRONG_PREPARED,
        _ => DW_E_UNKNOWN,
    }
}

/// The code of a step error.
pub(crate) fn step_code(e: StepError) -> i32 {
    match e {
        StepError::BadTimeStep => DW_E_BAD_TIME_STEP,
        StepError::NonFiniteLoad => DW_E_NON_FINITE_LOAD,
        StepError::ZeroDirection => DW_E_ZERO_DIRECTION,
        StepError::ZeroAxis => DW_E_ZERO_AXIS,
        StepError::ForceLength => DW_E_FORCE_LENGTH,
        StepError::OutputLength => DW_E_OUTPUT_LENGTH,
        StepError::StateLength => DW_E_STATE_LENGTH,
        StepError::Overflow => DW_E_OVERFLOW,
        StepError::WrongModel => DW_E_WRONG_MODEL,
        StepError::Stride => DW_E_STRIDE,
        StepError::PositionsLength => DW_E_POSITIONS_LENGTH,
        StepError::NoRenderMesh => DW_E_NO_RENDER_MESH,
        StepError::NodeRange => DW_E_NODE_RANGE,
        StepError::ForceModes => DW_E_FORCE_MODES,
        _ => DW_E_UNKNOWN,
    }
}

/// The description of `code`.
pub(crate) fn describe(code: i32) -> &'static CStr {
    CODES
        .iter()
        .find(|(_, c, _)| *c == code)
        .map_or(c"unknown DeepWarp error code", |(_, _, d)| d)
}
