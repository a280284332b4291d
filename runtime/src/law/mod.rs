//! The modal law: per mode j, one Newmark step of
//!
//! ```text
//! μ_j q̈_j + c̃_j q̇_j + (λ_j + μ_j k_j) q_j = f_j
//! ```
//!
//! with the asset's λ_j and c_j and each correction's term: the deformation damping's
//! c̃_j = c_j + χ_j g_j ρ² / (1 + s_j ρ²) (`deformation`), the period correction's modal mass
//! μ_j (`period`), and the whirl correction's stiffness k_j and radial share χ_j (`whirl`);
//! a correction the asset leaves out has zero coefficients, which give exactly the plain
//! law (c̃ = c, μ = 1, k = 0, χ = 1).
//!
//! [`crate::Prepared`] reads the asset's per-mode sections once into a [`Plan`]: one record
//! of [`RECORD`] words per mode, so the step's per-mode loop reads one record and looks
//! nothing up. A new correction is a module here, three words more per record, and a
//! version-3 law column group (`crate::model::flags::LAW_TERMS`).

pub(crate) mod deformation;
pub(crate) mod period;
pub(crate) mod whirl;

use crate::Real;

/// The largest amplitude ρ² any term uses: far past any pose a network was trained on, and
/// small enough that g ρ² stays finite in `f64`.
pub const RHO2_MAX: f64 = 1e6;

/// Words of one mode's record: λ, c, then (ι, gain, saturation) of the deformation
/// damping, the period correction and the whirl correction.
pub(crate) const RECORD: usize = 11;

/// One mode's coefficients ([`RECORD`] words).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Mode {
    pub lambda: Real,
    pub c: Real,
    /// The deformation damping's (ι, g, s).
    pub deformation: [Real; 3],
    /// The period correction's (ι, h, s).
    pub period: [Real; 3],
    /// The whirl correction's (ι, h, s).
    pub whirl: [Real; 3],
}

impl Mode {
    fn of(record: &[Real]) -> Self {
        let at = |i: usize| record.get(i).copied().unwrap_or(0.0);
        let three = |i: usize| [at(i), at(i + 1), at(i + 2)];
        Self {
            lambda: at(0),
            c: at(1),
            deformation: three(2),
            period: three(5),
            whirl: three(8),
        }
    }
}

/// The per-mode records of a model's law, borrowed from its prepared words.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Plan<'p> {
    records: &'p [Real],
}

impl<'p> Plan<'p> {
    /// The plan in `records` (r × [`RECORD`] words, as [`write`] left them).
    pub(crate) fn new(records: &'p [Real]) -> Self {
        Self { records }
    }

    /// Every mode's coefficients, in mode order.
    pub(crate) fn modes(&self) -> impl Iterator<Item = Mode> + '_ {
        self.records.chunks_exact(RECORD).map(Mode::of)
    }
}

/// Writes the plan of the per-mode slices (λ and c r long; each correction 3 r long, or
/// empty for zeros) into `dst` (r × [`RECORD`] words).
pub(crate) fn write(lambda: &[Real], c: &[Real], terms: [&[Real]; 3], dst: &mut [Real]) {
    for (j, record) in dst.chunks_exact_mut(RECORD).enumerate() {
        record.fill(0.0);
        record[0] = lambda.get(j).copied().unwrap_or(0.0);
        record[1] = c.get(j).copied().unwrap_or(0.0);
        for (t, term) in terms.iter().enumerate() {
            if let Some(k) = term.get(3 * j..3 * j + 3) {
                record[2 + 3 * t..5 + 3 * t].copy_from_slice(k);
            }
        }
    }
}
