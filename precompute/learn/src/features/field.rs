//! Discriminative features II and III, which depend on the force field (paper §3.3):
//!
//! - potential p: directional field with unit direction e: (x̄_i − c)·e, c the anchors'
//!   centroid, min–max scaled to [0, 1] over the body (the authors' code; the paper only says
//!   "re-map to [0, 1]"); circular field: the distance from x̄_i to the field's axis divided
//!   by the largest such distance, so p ∈ [0, 1] and p = 0 stays "on the axis";
//! - digression d (eq. 9): d_i = arccos( (x̄_i − x̄_a)/|x̄_i − x̄_a| · e ), x̄_a the anchor
//!   closest to node i (Euclidean, rest shape), d ∈ [0, π]; d = −1 for every node under a
//!   circular field. The authors' code feeds the cosine itself instead of the arccos; we
//!   implement the paper's definition (the rule: the paper wins where they differ).
//!   A node at its anchor's position (the anchors themselves) has no direction: d = π/2.
//!
//! All positions are the unit-sphere normalised rest positions; p and d are invariant to the
//! normalisation anyway (ratios and angles).

use nalgebra::Vector3;

/// The geometry of a force field, in mesh coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FieldShape {
    /// A uniform direction e (normalised on use).
    Directional {
        /// The force direction (non-zero).
        direction: [f64; 3],
    },
    /// Forces tangent to circles about an axis.
    Circular {
        /// A point on the axis (mesh coordinates).
        point: [f64; 3],
        /// The axis direction (non-zero).
        axis: [f64; 3],
    },
}

/// Potential p_i per node (see the module doc). `centroid` is the anchors' centroid and
/// `axis_point` the circular axis point, both already in the same (unit-sphere) coordinates as
/// `rest`. Constant projections (a body of one point) give p = 0.
pub fn potential(
    rest: &[[f64; 3]],
    centroid: Vector3<f64>,
    shape: &FieldShape,
    axis_point: Vector3<f64>,
) -> Vec<f64> {
    match shape {
        FieldShape::Directional { direction } => {
            let e = unit(direction);
            let proj: Vec<f64> = rest
                .iter()
                .map(|x| (Vector3::from(*x) - centroid).dot(&e))
                .collect();
            let lo = proj.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = proj.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let span = hi - lo;
            proj.iter()
                .map(|p| if span > 0.0 { (p - lo) / span } else { 0.0 })
                .collect()
        }
        FieldShape::Circular { axis, .. } => {
            let a = unit(axis);
            let dist: Vec<f64> = rest
                .iter()
                .map(|x| {
                    let r = Vector3::from(*x) - axis_point;
                    (r - a * a.dot(&r)).norm()
                })
                .collect();
            let max = dist.iter().copied().fold(0.0, f64::max);
            dist.iter()
                .map(|d| if max > 0.0 { d / max } else { 0.0 })
                .collect()
        }
    }
}

/// Digression d_i per node (eq. 9; see the module doc). `nearest_anchor[i]` is the rest
/// position of node i's closest anchor, in the coordinates of `rest`.
pub fn digression(rest: &[[f64; 3]], nearest_anchor: &[[f64; 3]], shape: &FieldShape) -> Vec<f64> {
    assert_eq!(rest.len(), nearest_anchor.len());
    match shape {
        FieldShape::Directional { direction } => {
            let e = unit(direction);
            rest.iter()
                .zip(nearest_anchor)
                .map(|(x, a)| {
                    let r = Vector3::from(*x) - Vector3::from(*a);
                    let n = r.norm();
                    if n > 0.0 {
                        // Clamp: round-off may put the cosine a hair outside [−1, 1].
                        (r.dot(&e) / n).clamp(-1.0, 1.0).acos()
                    } else {
                        std::f64::consts::FRAC_PI_2
                    }
                })
                .collect()
        }
        FieldShape::Circular { .. } => vec![-1.0; rest.len()],
    }
}

/// v/|v|, or 0 for a zero vector (callers validate directions; this only keeps NaN out).
pub(crate) fn unit(v: &[f64; 3]) -> Vector3<f64> {
    let v = Vector3::from(*v);
    let n = v.norm();
    if n > 0.0 { v / n } else { Vector3::zeros() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    const REST: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [0.0, -1.0, 1.0],
    ];

    #[test]
    fn directional_potential_by_hand() {
        // e = x̂, c = (0, 0, 0): projections 0, 1, 2, 0 → 0, ½, 1, 0.
        let d = FieldShape::Directional {
            direction: [2.0, 0.0, 0.0],
        };
        let p = potential(&REST, Vector3::zeros(), &d, Vector3::zeros());
        assert_eq!(p, vec![0.0, 0.5, 1.0, 0.0]);
        // e = (x̂ + ŷ)/√2, c = (1, 0, 0): projections −1, 0, 2, −2 (×1/√2) → 1/4, 1/2, 1, 0.
        let d = FieldShape::Directional {
            direction: [1.0, 1.0, 0.0],
        };
        let p = potential(&REST, Vector3::new(1.0, 0.0, 0.0), &d, Vector3::zeros());
        for (got, want) in p.iter().zip([0.25, 0.5, 1.0, 0.0]) {
            assert!((got - want).abs() < 1e-15, "{p:?}");
        }
    }

    #[test]
    fn circular_potential_by_hand() {
        // Axis along z through (0, 0, 5): distances 0, 1, √5, 1 → divided by √5.
        let c = FieldShape::Circular {
            point: [0.0; 3],
            axis: [0.0, 0.0, 3.0],
        };
        let p = potential(&REST, Vector3::zeros(), &c, Vector3::new(0.0, 0.0, 5.0));
        let s5 = 5f64.sqrt();
        for (got, want) in p.iter().zip([0.0, 1.0 / s5, 1.0, 1.0 / s5]) {
            assert!((got - want).abs() < 1e-15, "{p:?}");
        }
    }

    #[test]
    fn digression_by_hand() {
        // Every node's nearest anchor at the origin; e = ŷ.
        let anchors = [[0.0; 3]; 4];
        let d = FieldShape::Directional {
            direction: [0.0, 1.0, 0.0],
        };
        let dig = digression(&REST, &anchors, &d);
        // Node 0 sits on its anchor; node 1 ⟂ e; node 2 along (2,1,0): arccos(1/√5);
        // node 3 along (0,−1,1): arccos(−1/√2) = 3π/4.
        let want = [
            FRAC_PI_2,
            FRAC_PI_2,
            (1.0 / 5f64.sqrt()).acos(),
            PI - FRAC_PI_4,
        ];
        for (got, want) in dig.iter().zip(want) {
            assert!((got - want).abs() < 1e-15, "{dig:?}");
        }
        // Antiparallel gives π, parallel 0.
        let x = [[0.0, 3.0, 0.0], [0.0, -3.0, 0.0]];
        let dig = digression(&x, &[[0.0; 3]; 2], &d);
        assert_eq!(dig, vec![0.0, PI]);
        let c = FieldShape::Circular {
            point: [0.0; 3],
            axis: [1.0, 0.0, 0.0],
        };
        assert_eq!(digression(&REST, &anchors, &c), vec![-1.0; 4]);
    }
}
