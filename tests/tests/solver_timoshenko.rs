//! Linear cantilever under a tip load against Timoshenko beam theory, on three refinements.
//!
//! Reference: `fixtures/reference_values/timoshenko_cantilever.json` — δ = PL³/(3EI) +
//! PL/(κGA) with Cowper's κ = 10(1+ν)/(12+11ν) for a rectangle. Our FE model clamps the whole
//! x = 0 face and spreads P equally over the tip face's nodes, which matches neither of the
//! 2D elasticity solution's point clamps exactly; the Timoshenko/Cowper value is the reference
//! and the error is expected to fall as the mesh is refined (linear tets are too stiff in
//! bending and converge from below).
//!
//! Measured (L = 5, b = h = 1, ν = 0.3, release build; relative error of the tip deflection):
//!
//! | cells | tets | tip deflection | Timoshenko (Cowper κ) | error |
//! |---|---|---|---|---|
//! | 10×2×2 | 240 | 2.6135e-3 | 5.1530e-3 | 49.3 % |
//! | 20×4×4 | 1,920 | 4.0327e-3 | 5.1530e-3 | 21.7 % |
//! | 40×8×8 | 15,360 | 4.7559e-3 | 5.1530e-3 | 7.7 % |
//!
//! The error falls by 2.3–2.8× per halving of h (linear tets converge at first order in the
//! energy norm; bending locking makes coarse meshes much too stiff).

use deepwarp_fem::material::MaterialKind;
use deepwarp_tests::{Cantilever, reference};

#[test]
fn tip_deflection_converges_to_timoshenko() {
    let refv = reference("timoshenko_cantilever.json");
    assert!(refv["source"].is_string() || refv["source"].is_object() || refv["source"].is_array());
    let (length, side, young, poisson, force): (f64, f64, f64, f64, f64) =
        (5.0, 1.0, 1.0e5, 0.3, 1.0);
    let kappa = 10.0 * (1.0 + poisson) / (12.0 + 11.0 * poisson);
    let shear = young / (2.0 * (1.0 + poisson));
    let inertia = side * side.powi(3) / 12.0;
    let delta_ref = force * length.powi(3) / (3.0 * young * inertia)
        + force * length / (kappa * shear * side * side);
    let mut errors = Vec::new();
    for n in [2usize, 4, 8] {
        let beam = Cantilever {
            length,
            height: side,
            width: side,
            cells: [5 * n, n, n],
            young,
            poisson,
        };
        let (r, tip) = beam.solve(MaterialKind::Linear, force, 1);
        assert!(r.converged);
        assert!(
            r.newton_iterations <= 2,
            "a linear solve is one Newton step"
        );
        let delta = -tip[1];
        let err = (delta - delta_ref).abs() / delta_ref;
        eprintln!(
            "cells {:?}: delta = {delta:.6e}, reference {delta_ref:.6e}, error {err:.4}",
            beam.cells
        );
        errors.push(err);
        // Linear tets are stiffer than the continuum: the FE tip deflects less.
        assert!(
            delta < delta_ref * 1.02,
            "cells {:?}: {delta} vs {delta_ref}",
            beam.cells
        );
    }
    assert!(
        errors[1] < errors[0] && errors[2] < errors[1],
        "error must shrink: {errors:?}"
    );
    assert!(
        errors[2] < FINEST_TOLERANCE,
        "finest mesh error {}",
        errors[2]
    );
}

/// The finest mesh (40×8×8 cells, 15,360 tets) must be this close to the reference.
const FINEST_TOLERANCE: f64 = 0.10;
