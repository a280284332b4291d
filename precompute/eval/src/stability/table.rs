//! The stress cases: which asset variant each steps (the asset itself, a stiffer one, one
//! rebuilt at ν = 0.49), with which time step, load (a multiple of the reference load along
//! −y), start and damping, and for how long.

use super::variants::{Base, Variant};

/// How a case starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Start {
    Rest,
    /// At the static linear pose of this load (×g_ref), at rest; then released.
    StaticPose(f64),
    /// At the static linear pose of this load (×g_ref), turning in the whirl plane (the
    /// modes of the asset's whirl correction) at the plane's lowest linear rate √λ; then
    /// released. Steps with the whirl correction even undamped, and checks that the modal
    /// energy does not grow (the correction changes it on purpose, so it is not conserved).
    Whirl(f64),
}

pub(crate) struct CaseSpec {
    pub name: String,
    pub variant: Variant,
    pub dt: f64,
    pub steps: usize,
    /// Load as a multiple of g_ref (along −y).
    pub load: f64,
    pub start: Start,
    pub undamped: bool,
    pub long: bool,
    /// With a network: raise the load until the run's max |ũ| is at least this multiple of
    /// the training maximum (warping rotates the force, so ũ is not linear in the load).
    pub target_multiple: Option<f64>,
}

/// The case table: every case with its variant, time step, length, load and start. The two
/// long cases run `steps` steps, every other case `case_steps`.
pub(crate) fn cases(base: &Base, steps: usize, case_steps: usize) -> Vec<CaseSpec> {
    let c = |name: &str, variant, dt, load, start, undamped, long| CaseSpec {
        name: name.to_string(),
        variant,
        dt,
        steps: if long { steps } else { case_steps },
        load,
        start,
        undamped,
        long,
        target_multiple: None,
    };
    let beyond = if base.training_max_u.is_some() {
        "training range"
    } else {
        "reference"
    };
    let frame = 1.0 / 30.0;
    vec![
        c(
            "reference",
            Variant::Asset,
            frame,
            1.0,
            Start::Rest,
            false,
            false,
        ),
        c(
            "stiff k=1e7",
            Variant::Stiffness(1e7),
            frame,
            1.0,
            Start::Rest,
            false,
            false,
        ),
        c(
            "stiff k=1e9",
            Variant::Stiffness(1e9),
            frame,
            1.0,
            Start::Rest,
            false,
            false,
        ),
        c(
            "stiff k=1e9 undamped",
            Variant::Stiffness(1e9),
            frame,
            1.0,
            Start::Rest,
            true,
            false,
        ),
        c(
            "poisson 0.49",
            Variant::Poisson(0.49),
            frame,
            1.0,
            Start::Rest,
            false,
            false,
        ),
        c("dt=1", Variant::Asset, 1.0, 1.0, Start::Rest, false, false),
        c(
            "dt=1e-5",
            Variant::Asset,
            1e-5,
            1.0,
            Start::Rest,
            false,
            false,
        ),
        CaseSpec {
            target_multiple: Some(10.0),
            ..c(
                &format!("load 10x {beyond}"),
                Variant::Asset,
                frame,
                10.0,
                Start::Rest,
                false,
                false,
            )
        },
        c(
            &format!("load 1000x {beyond}"),
            Variant::Asset,
            frame,
            1000.0,
            Start::Rest,
            false,
            false,
        ),
        c(
            "zero load",
            Variant::Asset,
            frame,
            0.0,
            Start::Rest,
            false,
            false,
        ),
        c(
            "free vibration undamped",
            Variant::Asset,
            frame,
            0.0,
            Start::StaticPose(1.0),
            true,
            false,
        ),
        c(
            "long undamped free vibration",
            Variant::Asset,
            frame,
            0.0,
            Start::StaticPose(1.0),
            true,
            true,
        ),
        c(
            "long undamped whirl",
            Variant::Asset,
            frame,
            0.0,
            Start::Whirl(1.0),
            true,
            true,
        ),
        c(
            "long damped loaded",
            Variant::Asset,
            frame,
            1.0,
            Start::Rest,
            false,
            true,
        ),
    ]
}
