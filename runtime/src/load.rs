//! The load of one step and why a step can be refused ([`crate::Model::step`]): `f = f_forces + m g + f_circular` on the stored nodes, applied at the end of
//! the step (the host's Newmark convention).

use core::fmt;

use crate::Real;

/// The load applied at the end of a step: a uniform acceleration field, per-node forces on
/// the stored nodes, with the `circular` feature a circular field, or any sum of them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Load<'l> {
    /// Uniform acceleration g (direction × magnitude, mesh units / s²), applied as f_i = m_i g
    /// to every mesh node through the lumped masses — gravity.
    pub acceleration: [Real; 3],
    /// Forces on the stored nodes, 3 per stored node in stored-node order, or `None`.
    pub forces: Option<&'l [Real]>,
    /// A circular (torque-like) field about an axis, or `None`.
    #[cfg(feature = "circular")]
    pub circular: Option<Circular>,
}

/// A circular body-force field about an axis — the host's circular training fields
/// (`precompute::traindata::fields`, `FieldShape::Circular`): stored node i, at rest position
/// x̄_i, gets
///
/// ```text
/// f_i = m_i s (â × r_i) / |r_i|,   r_i = (x̄_i − c) − â (â · (x̄_i − c)),
/// ```
///
/// a body acceleration of constant magnitude s tangent to the circles about the axis (unit â
/// through the point c), zero on the axis. "On the axis" is |r_i| ≤ 1e-6 |x̄_i − c| (the host,
/// in f64, uses 1e-12 (1 + |x̄_i|)): f32 round-off leaves |r_i| ≈ 1e-7 |x̄_i − c| for a node
/// exactly on it, which must not get a full-size force in a random direction. As for per-node
/// forces, only stored nodes are loaded, which is exact when the asset stores every node.
///
/// Built only by [`Circular::new`], so a value always has a unit axis and finite numbers.
#[cfg(feature = "circular")]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circular {
    axis: [Real; 3],
    point: [Real; 3],
    magnitude: Real,
}

#[cfg(feature = "circular")]
impl Circular {
    /// The field about the axis `axis` (any nonzero length) through `point` (mesh
    /// coordinates) with acceleration `magnitude` (mesh units / s²; negative turns the other
    /// way).
    ///
    /// # Errors
    /// [`StepError::NonFiniteLoad`] if an input is not finite, [`StepError::ZeroAxis`] if the
    /// axis has zero length.
    pub fn new(axis: [Real; 3], point: [Real; 3], magnitude: Real) -> Result<Self, StepError> {
        if !axis.iter().chain(&point).all(|x| x.is_finite()) || !magnitude.is_finite() {
            return Err(StepError::NonFiniteLoad);
        }
        let axis = crate::vec3::unit(axis).ok_or(StepError::ZeroAxis)?;
        Ok(Self {
            axis,
            point,
            magnitude,
        })
    }

    /// The unit axis â.
    pub fn axis(&self) -> [Real; 3] {
        self.axis
    }

    /// The point c the axis passes through (mesh coordinates).
    pub fn point(&self) -> [Real; 3] {
        self.point
    }

    /// The magnitude s.
    pub fn magnitude(&self) -> Real {
        self.magnitude
    }

    /// f_i of a node of mass `m` at rest position `x` (see the type's doc).
    #[inline]
    pub(crate) fn force(&self, x: &[Real], m: Real) -> [Real; 3] {
        let (a, c) = (self.axis, self.point);
        let r = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
        let along = a[0] * r[0] + a[1] * r[1] + a[2] * r[2];
        let rp = [
            r[0] - a[0] * along,
            r[1] - a[1] * along,
            r[2] - a[2] * along,
        ];
        let n2 = rp[0] * rp[0] + rp[1] * rp[1] + rp[2] * rp[2];
        let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
        // A point so far away that |r|² overflows: a NaN force, which the step refuses
        // (StepError::Overflow) rather than silently loading nothing.
        if !r2.is_finite() {
            return [Real::NAN; 3];
        }
        if n2 <= 1e-12 * r2 {
            return [0.0; 3];
        }
        let k = m * self.magnitude / libm::sqrtf(n2);
        let t = crate::vec3::cross(a, rp);
        [k * t[0], k * t[1], k * t[2]]
    }
}

impl<'l> Load<'l> {
    /// No load at all.
    pub const NONE: Load<'static> = Load {
        acceleration: [0.0; 3],
        forces: None,
        #[cfg(feature = "circular")]
        circular: None,
    };

    /// A uniform acceleration g.
    pub const fn uniform(acceleration: [Real; 3]) -> Self {
        Self {
            acceleration,
            forces: None,
            #[cfg(feature = "circular")]
            circular: None,
        }
    }

    /// A circular field about `axis` through `point` with magnitude `magnitude` (see
    /// [`Circular`]).
    ///
    /// # Errors
    /// As [`Circular::new`].
    #[cfg(feature = "circular")]
    pub fn circular(axis: [Real; 3], point: [Real; 3], magnitude: Real) -> Result<Self, StepError> {
        Ok(Self::NONE.with_circular(Circular::new(axis, point, magnitude)?))
    }

    /// This load plus a circular field.
    #[cfg(feature = "circular")]
    pub const fn with_circular(self, circular: Circular) -> Self {
        Self {
            acceleration: self.acceleration,
            forces: self.forces,
            circular: Some(circular),
        }
    }

    /// A uniform field given as a direction (any nonzero length) and a magnitude.
    ///
    /// # Errors
    /// [`StepError::NonFiniteLoad`] if an input is not finite or the acceleration overflows
    /// `f32`, [`StepError::ZeroDirection`]
    /// if the direction has zero length.
    pub fn directional(direction: [Real; 3], magnitude: Real) -> Result<Self, StepError> {
        if !direction.iter().all(|x| x.is_finite()) || !magnitude.is_finite() {
            return Err(StepError::NonFiniteLoad);
        }
        let len = libm::sqrtf(direction.iter().map(|x| x * x).sum());
        if len == 0.0 || !len.is_finite() {
            return Err(StepError::ZeroDirection);
        }
        // Scale by the unit direction: a tiny direction with a huge magnitude would overflow
        // magnitude / len (and 0 · inf is NaN), so the product is checked, not assumed.
        let g = direction.map(|x| (x / len) * magnitude);
        if !g.iter().all(|x| x.is_finite()) {
            return Err(StepError::NonFiniteLoad);
        }
        Ok(Self::uniform(g))
    }

    /// Per-node forces on the stored nodes (3 per stored node).
    pub const fn forces(forces: &'l [Real]) -> Self {
        Self {
            acceleration: [0.0; 3],
            forces: Some(forces),
            #[cfg(feature = "circular")]
            circular: None,
        }
    }

    /// This load plus per-node forces.
    pub const fn with_forces(self, forces: &'l [Real]) -> Self {
        Self {
            acceleration: self.acceleration,
            forces: Some(forces),
            #[cfg(feature = "circular")]
            circular: self.circular,
        }
    }

    /// The circular field, if any (always `None` without the `circular` feature).
    #[inline]
    pub(crate) fn circular_field(&self) -> Option<&CircularField> {
        #[cfg(feature = "circular")]
        {
            self.circular.as_ref()
        }
        #[cfg(not(feature = "circular"))]
        {
            None
        }
    }
}

/// Why a step (or a state replacement) was refused. The state is unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StepError {
    /// dt is not finite or not > 0.
    BadTimeStep,
    /// A load (or state) component is NaN or infinite, or a displacement or position given to
    /// [`crate::Model::render_positions`] or [`crate::Model::render_normals`].
    NonFiniteLoad,
    /// [`Load::directional`] got a zero-length direction.
    ZeroDirection,
    /// A circular field's axis has zero length.
    ZeroAxis,
    /// The per-node force slice is not 3 × stored nodes long.
    ForceLength,
    /// The output buffer is not 3 × output nodes long.
    OutputLength,
    /// A state slice passed to `set_state` is not r long.
    StateLength,
    /// Finite inputs whose result would not be finite in `f32` (a load of ~1e30, say).
    Overflow,
    /// The [`crate::State`] was made for another [`crate::Model`] (a different asset CRC or
    /// shape).
    WrongModel,
    /// A vertex stride below 3 floats ([`crate::Model::output_positions`]).
    Stride,
    /// A positions buffer too short for its vertex count and stride.
    PositionsLength,
    /// The model has no render mesh ([`crate::Model::render_positions`],
    /// [`crate::Model::render_normals`]).
    NoRenderMesh,
    /// A node range of a stage that is reversed or reaches past the model's nodes, or an
    /// output slice whose length is not 3 per node of the range.
    NodeRange,
    /// The modal force slice of [`crate::Model::project`] or [`crate::Model::integrate`] is
    /// not r long.
    ForceModes,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            StepError::BadTimeStep => "time step must be finite and positive",
            StepError::NonFiniteLoad => "load is not finite",
            StepError::ZeroDirection => "uniform field direction has zero length",
            StepError::ZeroAxis => "circular field axis has zero length",
            StepError::ForceLength => "force buffer length is not 3 x stored nodes",
            StepError::OutputLength => "output buffer length is not 3 x output nodes",
            StepError::StateLength => "state length is not the mode count",
            StepError::Overflow => "step result overflows f32",
            StepError::WrongModel => "state belongs to another model",
            StepError::Stride => "vertex stride is below 3 floats",
            StepError::PositionsLength => "positions buffer is too short for its vertices",
            StepError::NoRenderMesh => "the model has no render mesh",
            StepError::NodeRange => "node range reversed, out of bounds or not matching its slice",
            StepError::ForceModes => "modal force slice is not one word per mode",
        })
    }
}

impl core::error::Error for StepError {}

#[cfg(feature = "circular")]
pub(crate) type CircularField = Circular;

#[cfg(not(feature = "circular"))]
#[derive(Clone, Copy, Debug)]
pub(crate) enum CircularField {}

#[cfg(not(feature = "circular"))]
impl CircularField {
    fn force(&self, _: &[Real], _: Real) -> [Real; 3] {
        match *self {}
    }
}

/// Stored node i's per-node force: its entry of `forces` plus the circular field's f_i.
#[inline]
pub(crate) fn node_force(
    forces: Option<&[Real]>,
    circular: Option<&CircularField>,
    i: usize,
    rest: &[Real],
    mass: Real,
) -> [Real; 3] {
    let f = match forces.and_then(|f| f.get(3 * i..3 * i + 3)) {
        Some(s) => [s[0], s[1], s[2]],
        None => [0.0; 3],
    };
    match circular {
        Some(c) => {
            let t = c.force(rest, mass);
            [f[0] + t[0], f[1] + t[1], f[2] + t[2]]
        }
        None => f,
    }
}
