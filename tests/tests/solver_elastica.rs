//! Large deflection: a slender cantilever under a dead tip load at α = PL²/EI up to 10, against
//! the elastica (Bisshopp & Drucker 1945; the tabulated rows of Mattiasson 1981, Table 1, in
//! `fixtures/reference_values/elastica_tip_load.json`, cross-checked there by our own
//! elliptic-integral and shooting solution).
//!
//! Linear tets are stiffer in bending than the continuum (with two cells through the
//! thickness, much stiffer). We account for it honestly: the discrete beam's own bending
//! stiffness EI_h is measured from its linear compliance under a small tip load,
//! EI_h = P₀L³/(3δ₀), and the load for each α is P = α EI_h / L². What is then tested is the
//! geometric nonlinearity — the elastica's shape — not the element's bending accuracy, which
//! the Timoshenko test measures separately.
//!
//! Measured (L = 1, h = b = 0.02, 100×2×2 cells, 2,400 tets, k = 1e7, ν = 0.3, release;
//! EI_h / EI = 1.979 — two cells through the thickness lock heavily):
//!
//! | α | v/L ref | co-rot. | StVK | Neo-Hookean | u/L ref | co-rot. | StVK | Neo-Hookean |
//! |---|---|---|---|---|---|---|---|---|
//! | 1 | 0.30172 | 0.30067 | 0.30064 | 0.30070 | 0.05643 | 0.05763 | 0.05765 | 0.05763 |
//! | 2 | 0.49346 | 0.49153 | 0.49146 | 0.49161 | 0.16064 | 0.16317 | 0.16322 | 0.16317 |
//! | 5 | 0.71379 | 0.71211 | 0.71198 | 0.71228 | 0.38763 | 0.39116 | 0.39130 | 0.39120 |
//! | 10 | 0.81061 | 0.81001 | 0.80982 | 0.81026 | 0.55500 | 0.55801 | 0.55822 | 0.55809 |
//!
//! Every entry is within 0.004 of the elastica. The tip is the mean of the tip face's nodes;
//! root strains reach ≈ 10 % at α = 10, where the three laws begin to differ.

use deepwarp_fem::material::MaterialKind;
use deepwarp_tests::{Cantilever, reference};

fn beam() -> Cantilever {
    Cantilever {
        length: 1.0,
        height: 0.02,
        width: 0.02,
        cells: [100, 2, 2],
        young: 1.0e7,
        poisson: 0.3,
    }
}

/// EI_h from the linear compliance of the discrete beam.
fn discrete_bending_stiffness(b: &Cantilever) -> f64 {
    // The linear law is exactly linear in P, so any p0 gives the same compliance; root strain
    // ≈ p0 L (h/2) / EI = 1e-3 keeps the solve far above the round-off of F − I.
    let p0 = 0.1 * b.young * b.second_moment() / (b.length * b.length);
    let (r, tip) = b.solve(MaterialKind::Linear, p0, 1);
    assert!(
        r.converged,
        "linear solve: residual {} tolerance {} failure {:?} iterations {}",
        r.residual, r.tolerance, r.failure, r.newton_iterations
    );
    p0 * b.length.powi(3) / (3.0 * -tip[1])
}

fn check(kind: MaterialKind, alphas: &[f64], tol: f64) {
    let b = beam();
    let ei_h = discrete_bending_stiffness(&b);
    eprintln!("EI_h / EI = {:.4}", ei_h / (b.young * b.second_moment()));
    let table = reference("elastica_tip_load.json");
    for &alpha in alphas {
        let row = table["values"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["alpha"].as_f64() == Some(alpha))
            .expect("alpha tabulated");
        let v_ref = row["v_over_L"].as_f64().unwrap();
        let u_ref = row["u_over_L"].as_f64().unwrap();
        let force = alpha * ei_h / (b.length * b.length);
        let steps = (2.0 * alpha).ceil() as usize + 2;
        let (r, tip) = b.solve(kind, force, steps);
        assert!(r.converged, "{kind} alpha {alpha}: Newton did not converge");
        let v = -tip[1] / b.length;
        let u = -tip[0] / b.length;
        eprintln!(
            "{kind} alpha {alpha}: v/L {v:.5} (ref {v_ref}), u/L {u:.5} (ref {u_ref}), {} Newton iterations",
            r.newton_iterations
        );
        assert!(
            (v - v_ref).abs() < tol,
            "{kind} alpha {alpha}: v/L {v} vs {v_ref}"
        );
        assert!(
            (u - u_ref).abs() < tol,
            "{kind} alpha {alpha}: u/L {u} vs {u_ref}"
        );
    }
}

#[test]
fn corotational_cantilever_follows_the_elastica() {
    check(MaterialKind::Corotational, &[1.0, 2.0, 5.0, 10.0], TOL);
}

#[test]
fn neo_hookean_cantilever_follows_the_elastica() {
    check(MaterialKind::NeoHookean, &[1.0, 2.0, 5.0, 10.0], TOL);
}

#[test]
fn stvk_cantilever_follows_the_elastica() {
    check(MaterialKind::Stvk, &[1.0, 2.0, 5.0, 10.0], TOL);
}

/// Allowed |FE − elastica| in v/L and u/L.
const TOL: f64 = 0.006;
