//! What `deepwarp build` adds to a body's modal asset beyond its modes: the correction network
//! with its static per-node data, and the dynamics corrections measured on the nonlinear body
//! ([`crate::damping::Corrections`]).

use crate::damping::{Corrections, Measured};
use crate::error::EvalError;
use deepwarp_fem::fem::Model;
use deepwarp_fem::progress::Progress;
use deepwarp_learn::asset::{ModalAsset, ModelModes};
use deepwarp_learn::features::StaticNodeData;
use deepwarp_learn::net::NetFile;

/// The additions and what they need.
pub struct Additions<'a> {
    /// The network to embed, if any.
    pub net: Option<&'a NetFile>,
    /// The body's Poisson ratio (a network input).
    pub poisson: f64,
    /// The corrections to measure.
    pub corrections: Corrections,
    /// The stiffness-proportional Rayleigh coefficient (what the deformation damping scales).
    pub beta: f64,
    /// The nonlinear body the corrections are measured on (needed when any is asked for).
    pub truth: Option<&'a Model>,
}

impl std::fmt::Debug for Additions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Additions")
            .field("net", &self.net.map(NetFile::kind))
            .field("poisson", &self.poisson)
            .field("corrections", &self.corrections)
            .field("beta", &self.beta)
            .field("truth", &self.truth.is_some())
            .finish()
    }
}

/// `asset` (of the linear body `lin` with modes `modes`) with `add`'s network and measured
/// corrections, and what the measurement found. A network trained on bodies held less than
/// this one is reported through `progress` as a warning.
///
/// # Errors
/// [`EvalError`] for the static node data, the network's embedding, a correction asked for
/// without a `truth`, or the measurement.
pub fn add(
    mut asset: ModalAsset,
    lin: &Model,
    modes: &ModelModes,
    add: &Additions<'_>,
    progress: &dyn Progress,
) -> Result<(ModalAsset, Measured), EvalError> {
    let mut measured = Measured::default();
    if add.net.is_none() && !add.corrections.any() {
        return Ok((asset, measured));
    }
    let data = StaticNodeData::from_fixed_dofs(lin.mesh(), lin.fixed_dofs())?;
    if let Some(file) = add.net {
        if let Some(w) = file.hold_warning(&data) {
            progress.warn(&w);
        }
        asset = asset.with_net(&data, add.poisson, file.to_bytes()?)?;
    }
    if add.corrections.any() {
        let Some(truth) = add.truth else {
            return Err(EvalError::Invalid(
                "the dynamics corrections need the nonlinear body".into(),
            ));
        };
        measured = add
            .corrections
            .measure(truth, lin, modes, &data, add.beta, progress)?;
        asset.deformation_damping = measured.deformation_damping.clone();
        asset.period_correction = measured.period_correction.clone();
        asset.whirl_correction = measured.whirl_correction.clone();
    }
    Ok((asset, measured))
}
