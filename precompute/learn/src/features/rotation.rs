//! The local rotation of eq. 6: G_i = Σ_k (ũ_k − ũ_i) w_ikᵀ from the least-squares stencil
//! (P_i P_iᵀ)⁻¹ P_i over the 1-ring, its skew part's axial vector w_i (= ½ ∇ × ũ), and
//! R_i = exp([w_i]×) by Rodrigues' formula (paper §3.2, eq. 6).
//!
//! The authors' code takes ½ curl per tet from the shape-function gradients and averages it
//! over the incident tets; the issue asks for the stencil instead, because the runtime holds
//! the stencil (it needs it for warping anyway), so training and run time compute w_i the
//! same way.

use super::stencil::StencilData;
use nalgebra::{Matrix3, Vector3};

/// G_i = Σ_k (ũ_k − ũ_i) w_ikᵀ for node `i` (G_ab = ∂ũ_a/∂x_b); `u` is the full displacement
/// (3N). A node without stencil neighbours gets G = 0.
pub fn displacement_gradient(stencil: &StencilData, i: usize, u: &[f64]) -> Matrix3<f64> {
    let ui = Vector3::new(u[3 * i], u[3 * i + 1], u[3 * i + 2]);
    let mut g = Matrix3::zeros();
    for e in stencil.offsets[i]..stencil.offsets[i + 1] {
        let k = stencil.neighbours[e];
        let du = Vector3::new(u[3 * k], u[3 * k + 1], u[3 * k + 2]) - ui;
        g += du * Vector3::from(stencil.weights[e]).transpose();
    }
    g
}

/// The axial vector of skew(G) = (G − Gᵀ)/2: w with [w]× = skew(G), i.e. ½ curl for G = ∇u.
pub fn axial_vector(g: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        g[(2, 1)] - g[(1, 2)],
        g[(0, 2)] - g[(2, 0)],
        g[(1, 0)] - g[(0, 1)],
    )
}

/// The coefficients (a, b) of modal warping's W_MW(w) = ∫₀¹ exp(s[w]×) ds = I + a [w]× +
/// b [w]×² (paper eq. 4, static form) for t2 = |w|²: a = (1 − cos θ)/θ², b = (θ − sin θ)/θ³.
///
/// Precision: a is computed as ½ (sin(θ/2)/(θ/2))², free of the cancellation in 1 − cos θ;
/// b's numerator cancels (relative error ≈ 6ε/θ²), so below θ² = 10⁻² both come from their
/// Taylor series to θ⁸ (next terms < 10⁻¹⁹), and above it the closed form is good to ≈ 10⁻¹³.
pub fn modal_warp_coefficients(t2: f64) -> (f64, f64) {
    if t2 < 1e-2 {
        (
            0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0 * (1.0 - t2 / 90.0))),
            1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0 * (1.0 - t2 / 110.0))),
        )
    } else {
        let t = t2.sqrt();
        let s = (0.5 * t).sin() / (0.5 * t);
        (0.5 * s * s, (t - t.sin()) / (t2 * t))
    }
}

/// W_MW(w) u − u = a (w × u) + b (w × (w × u)): modal warping's change of a node's
/// displacement u under its rotation vector w ([`modal_warp_coefficients`]).
pub fn modal_warp_delta(u: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    let (a, b) = modal_warp_coefficients(w.norm_squared());
    let wu = w.cross(u);
    a * wu + b * w.cross(&wu)
}

/// The cross-product matrix [w]×, [w]× v = w × v.
pub fn cross_matrix(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// exp([w]×) = I + (sin θ/θ)[w]× + ((1 − cos θ)/θ²)[w]×², θ = |w| (Rodrigues). Near θ = 0 the
/// coefficients come from their Taylor series, so a tiny w gives I + [w]× to full precision
/// instead of the cancellation in 1 − cos θ.
pub fn exp_so3(w: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = w.norm_squared();
    let (a, b) = if t2 < 1e-8 {
        // Truncation error of the series below θ⁴/120 ≈ 1e-18.
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        let t = t2.sqrt();
        (t.sin() / t, (1.0 - t.cos()) / t2)
    };
    let k = cross_matrix(w);
    Matrix3::identity() + a * k + b * (k * k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axial_vector_of_a_skew_matrix_and_half_curl() {
        let w = Vector3::new(0.3, -0.2, 0.7);
        assert!((axial_vector(&cross_matrix(&w)) - w).norm() < 1e-15);
        // u = (−z, 0, x) has curl (0, −2, 0): w = (0, −1, 0).
        let g = Matrix3::new(0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0);
        assert!((axial_vector(&g) - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-15);
        // A symmetric G has no rotation.
        let s = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 5.0, 3.0, 5.0, 6.0);
        assert_eq!(axial_vector(&s), Vector3::zeros());
    }

    #[test]
    fn rodrigues_matches_the_axis_angle_rotation() {
        for w in [
            Vector3::new(0.3, -0.2, 0.7),
            Vector3::new(0.0, 0.0, std::f64::consts::PI),
            Vector3::new(1e-6, 2e-7, -3e-6),
            Vector3::new(2.0, 1.0, -4.0),
        ] {
            let r = exp_so3(&w);
            let reference = nalgebra::Rotation3::new(w).into_inner();
            assert!((r - reference).norm() < 1e-14, "{w:?}");
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
            assert!((r.determinant() - 1.0).abs() < 1e-14);
        }
        assert_eq!(exp_so3(&Vector3::zeros()), Matrix3::identity());
    }
}
