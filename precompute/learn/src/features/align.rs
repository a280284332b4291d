//! The rotation-invariant alignment of paper §5 (Fig. 11): a rotation Q with Q ũ = |ũ| ŷ
//! (ũ onto +y), then about y so that w lies in the xy-plane on the +x side:
//! Q w = (|w| sin θ, |w| cos θ, 0), θ = ∠(ũ, w) ∈ [0, π]. The kinematic features are then the
//! three scalars |ũ|, |w|, θ; δu is learned as Q δu and rotated back by Qᵀ.
//!
//! Convention: the paper puts ũ on +y and w in the xy-plane (its reference direction −x is
//! only a label); the authors' code uses −y and the z axis. Any fixed right-handed convention
//! is equivalent; this one puts w's part perpendicular to ũ on +x, so the aligned frame's rows
//! are (ê_x, ê_y, ê_z) = (ŵ_⊥, ũ̂, ŵ_⊥ × ũ̂).
//!
//! Degenerate cases (chosen so that nothing is NaN and the frame is a rotation):
//! - |ũ| < [`TINY`]: Q = I (as the authors' code), θ = π/2;
//! - |w_⊥| < [`TINY`]·max(|w|, 1) (w ∥ ũ or w = 0): ê_x is the unit vector along the world
//!   axis least aligned with ũ, made perpendicular to ũ — deterministic, but not invariant
//!   under rotations about ũ (no choice can be: the features carry no direction there);
//!   θ = π/2 when |w| < [`TINY`].

use nalgebra::{Matrix3, Vector3};

/// Norms below this count as zero.
pub const TINY: f64 = 1e-14;

/// The aligned frame of one node and its three kinematic features.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    /// Rows are the aligned frame's axes in world coordinates: v_aligned = q v_world.
    pub q: Matrix3<f64>,
    /// |ũ|.
    pub u_norm: f64,
    /// |w|.
    pub w_norm: f64,
    /// ∠(ũ, w) ∈ [0, π].
    pub angle: f64,
}

impl Alignment {
    /// Align ũ and w (any units: only directions and norms enter).
    pub fn new(u: &Vector3<f64>, w: &Vector3<f64>) -> Alignment {
        let u_norm = u.norm();
        let w_norm = w.norm();
        let angle = if u_norm < TINY || w_norm < TINY {
            std::f64::consts::FRAC_PI_2
        } else {
            // atan2 of |u × w| and u·w is accurate at every angle (acos loses digits near 0, π).
            u.cross(w).norm().atan2(u.dot(w))
        };
        if u_norm < TINY {
            return Alignment {
                q: Matrix3::identity(),
                u_norm,
                w_norm,
                angle,
            };
        }
        let ey = u / u_norm;
        let w_perp = w - ey * ey.dot(w);
        let ex = if w_perp.norm() >= TINY * w_norm.max(1.0) {
            w_perp.normalize()
        } else {
            let axis = (0..3)
                .min_by(|&a, &b| ey[a].abs().total_cmp(&ey[b].abs()))
                .unwrap_or(0);
            let e = Vector3::ith(axis, 1.0);
            (e - ey * ey.dot(&e)).normalize()
        };
        let ez = ex.cross(&ey);
        Alignment {
            q: Matrix3::from_rows(&[ex.transpose(), ey.transpose(), ez.transpose()]),
            u_norm,
            w_norm,
            angle,
        }
    }

    /// A world vector in the aligned frame: Q v.
    pub fn to_aligned(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.q * v
    }

    /// An aligned-frame vector back in world coordinates: Qᵀ v.
    pub fn to_world(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.q.transpose() * v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn rand_vec(rng: &mut ChaCha8Rng) -> Vector3<f64> {
        Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
    }

    #[test]
    fn aligned_vectors_are_canonical() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for _ in 0..100 {
            let (u, w) = (rand_vec(&mut rng), rand_vec(&mut rng));
            let a = Alignment::new(&u, &w);
            assert!((a.q * a.q.transpose() - Matrix3::identity()).norm() < 1e-14);
            assert!((a.q.determinant() - 1.0).abs() < 1e-14);
            let ua = a.to_aligned(&u);
            assert!((ua - Vector3::new(0.0, u.norm(), 0.0)).norm() < 1e-14);
            let wa = a.to_aligned(&w);
            let expect = Vector3::new(w.norm() * a.angle.sin(), w.norm() * a.angle.cos(), 0.0);
            assert!((wa - expect).norm() < 1e-14, "{wa:?} vs {expect:?}");
            let cos = u.dot(&w) / (u.norm() * w.norm());
            assert!((a.angle - cos.acos()).abs() < 1e-12);
        }
    }

    #[test]
    fn alignment_is_rotation_invariant() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..50 {
            let (u, w, d) = (rand_vec(&mut rng), rand_vec(&mut rng), rand_vec(&mut rng));
            let rot = nalgebra::Rotation3::new(rand_vec(&mut rng) * 3.0).into_inner();
            let a = Alignment::new(&u, &w);
            let b = Alignment::new(&(rot * u), &(rot * w));
            assert!((a.u_norm - b.u_norm).abs() < 1e-14);
            assert!((a.w_norm - b.w_norm).abs() < 1e-14);
            assert!((a.angle - b.angle).abs() < 1e-12);
            // The same aligned-frame correction maps to rotated world corrections.
            assert!((b.to_world(&d) - rot * a.to_world(&d)).norm() < 1e-13);
            assert!((a.to_world(&a.to_aligned(&d)) - d).norm() < 1e-15);
        }
    }

    #[test]
    fn degenerate_inputs_give_rotations_not_nan() {
        let zero = Vector3::zeros();
        let a = Alignment::new(&zero, &Vector3::new(1.0, 0.0, 0.0));
        assert_eq!(a.q, Matrix3::identity());
        assert_eq!(a.angle, std::f64::consts::FRAC_PI_2);
        let u = Vector3::new(0.0, 0.0, 2.0);
        for w in [zero, Vector3::new(0.0, 0.0, -3.0)] {
            let a = Alignment::new(&u, &w);
            assert!(a.q.iter().all(|x| x.is_finite()));
            assert!((a.q * a.q.transpose() - Matrix3::identity()).norm() < 1e-14);
            assert!((a.to_aligned(&u) - Vector3::new(0.0, 2.0, 0.0)).norm() < 1e-14);
        }
        assert_eq!(
            Alignment::new(&u, &Vector3::new(0.0, 0.0, -3.0)).angle,
            std::f64::consts::PI
        );
    }
}
