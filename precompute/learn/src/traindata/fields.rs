//! The force fields of the training set (paper §3.2, §5) and their seeded sampling.
//!
//! - **Directional**: a uniform body acceleration along e = [sin β cos α, cos β, sin β sin α],
//!   α, β uniform on [0, π/2] (the paper's "semi-hemisphere"; with `full_sphere`, α on
//!   [0, 2π) and β on [0, π], for bodies or uses the paper's octant does not cover — it only
//!   samples e_x, e_y, e_z ≥ 0).
//! - **Circular**: a body force of constant magnitude tangent to the circles about an axis
//!   through the anchors' centroid, t_i = â × r_i / |r_i| with r_i the offset of x̄_i from the
//!   axis (zero on the axis). Axes: x, y, z for the first three circular fields (torsion and
//!   the two in-plane swirls of a beam), then e(α, β) sampled as for directional fields.
//!
//! Each field's nodal force is f_i = m_i · (unit direction at i), m_i the lumped mass (a body
//! acceleration, like gravity); its magnitude is set later by the ramp.
//!
//! Sampling uses SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014): tiny, seedable, and stable across versions of any crate, so a seed
//! names the same data set forever. Directional and circular fields draw from separate streams,
//! so adding circular fields does not change the directional ones.

use crate::features::FieldShape;
use deepwarp_fem::fem::Model;
use nalgebra::Vector3;
use std::f64::consts::{FRAC_PI_2, PI};

/// SplitMix64: a 64-bit state advanced by the golden-ratio increment, output by a mixing hash.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on [0, 1): the top 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The paper's direction e(α, β) = [sin β cos α, cos β, sin β sin α].
pub fn direction(alpha: f64, beta: f64) -> [f64; 3] {
    [
        beta.sin() * alpha.cos(),
        beta.cos(),
        beta.sin() * alpha.sin(),
    ]
}

/// One sampled (α, β): the paper's octant, or the whole sphere.
fn sample_angles(rng: &mut SplitMix64, full_sphere: bool) -> (f64, f64) {
    if full_sphere {
        (2.0 * PI * rng.next_f64(), PI * rng.next_f64())
    } else {
        (FRAC_PI_2 * rng.next_f64(), FRAC_PI_2 * rng.next_f64())
    }
}

/// `count` directional field directions for `seed`.
pub fn directional_directions(seed: u64, count: usize, full_sphere: bool) -> Vec<[f64; 3]> {
    let mut rng = SplitMix64::new(seed);
    (0..count)
        .map(|_| {
            let (a, b) = sample_angles(&mut rng, full_sphere);
            direction(a, b)
        })
        .collect()
}

/// `count` circular field axes for `seed`: x, y, z, then sampled directions.
pub fn circular_axes(seed: u64, count: usize, full_sphere: bool) -> Vec<[f64; 3]> {
    // A different stream from the directional fields' (any fixed odd constant).
    let mut rng = SplitMix64::new(seed ^ 0x5DEE_CE66_D1CE_4E5B);
    (0..count)
        .map(|j| match j {
            0 => [1.0, 0.0, 0.0],
            1 => [0.0, 1.0, 0.0],
            2 => [0.0, 0.0, 1.0],
            _ => {
                let (a, b) = sample_angles(&mut rng, full_sphere);
                direction(a, b)
            }
        })
        .collect()
}

/// The unit-magnitude nodal force of a field (length 3N, zero at anchored DOFs).
pub fn unit_force(model: &Model, shape: &FieldShape) -> Vec<f64> {
    let nodes = model.mesh().nodes();
    let mass = model.lumped_mass();
    let fixed = model.fixed_dofs();
    let mut f = vec![0.0; 3 * nodes.len()];
    for (i, x) in nodes.iter().enumerate() {
        let dir = match shape {
            FieldShape::Directional { direction } => crate::features::field::unit(direction),
            FieldShape::Circular { point, axis } => {
                let a = crate::features::field::unit(axis);
                let r = Vector3::from(*x) - Vector3::from(*point);
                let r = r - a * a.dot(&r);
                let n = r.norm();
                // On the axis (n ≈ 0 relative to the body) the tangent is undefined: no force.
                if n > 1e-12 * (1.0 + Vector3::from(*x).norm()) {
                    a.cross(&r) / n
                } else {
                    Vector3::zeros()
                }
            }
        };
        for k in 0..3 {
            if !fixed[3 * i + k] {
                f[3 * i + k] = mass[i] * dir[k];
            }
        }
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_values() {
        // First outputs for seed 1234567, from the reference algorithm (Vigna's splitmix64.c).
        let mut r = SplitMix64::new(1234567);
        assert_eq!(r.next_u64(), 6457827717110365317);
        assert_eq!(r.next_u64(), 3203168211198807973);
        let mut r = SplitMix64::new(7);
        for _ in 0..1000 {
            let x = r.next_f64();
            assert!((0.0..1.0).contains(&x));
        }
    }

    #[test]
    fn directions_are_unit_and_in_the_octant() {
        let d = directional_directions(3, 200, false);
        assert_eq!(d, directional_directions(3, 200, false));
        assert_ne!(d, directional_directions(4, 200, false));
        for e in &d {
            assert!((Vector3::from(*e).norm() - 1.0).abs() < 1e-15);
            assert!(e.iter().all(|&c| c >= 0.0));
        }
        let full = directional_directions(3, 200, true);
        assert!(full.iter().any(|e| e[1] < 0.0) && full.iter().any(|e| e[0] < 0.0));
        assert_eq!(direction(0.0, 0.0), [0.0, 1.0, 0.0]);
        let axes = circular_axes(9, 5, false);
        assert_eq!(
            &axes[..3],
            &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        );
    }
}
