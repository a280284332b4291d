//! Deformed positions of the output nodes, written into an engine's interleaved vertex buffer.

use super::Model;
use crate::{Real, StepError};

impl Model<'_> {
    /// Writes rest + u of every output node into `positions`, output node k's x, y, z at
    /// `positions[k * stride..k * stride + 3]`; the other floats of each vertex (normals,
    /// texture coordinates) are left as they are. `displacements` is [`Model::step`]'s output
    /// (3 per output node); `stride` is the vertex size in floats (≥ 3), and `positions` must
    /// hold `(N_o − 1) stride + 3` floats or more.
    ///
    /// # Errors
    /// [`StepError::OutputLength`] unless `displacements` is [`Model::output_len`] long,
    /// [`StepError::Stride`] for a stride below 3, [`StepError::PositionsLength`] for a
    /// `positions` buffer too short. Nothing is written on error.
    pub fn output_positions(
        &self,
        displacements: &[Real],
        positions: &mut [Real],
        stride: usize,
    ) -> Result<(), StepError> {
        if displacements.len() != self.output_len() {
            return Err(StepError::OutputLength);
        }
        check_strided(positions.len(), stride, self.output_node_count())?;
        let rest = self.rest_positions();
        for ((&s, u), dst) in self
            .output_nodes()
            .iter()
            .zip(displacements.chunks_exact(3))
            .zip(positions.chunks_mut(stride))
        {
            let i = s as usize;
            if let (Some(x), Some(d)) = (rest.get(3 * i..3 * i + 3), dst.get_mut(..3)) {
                d[0] = x[0] + u[0];
                d[1] = x[1] + u[1];
                d[2] = x[2] + u[2];
            }
        }
        Ok(())
    }
}

/// Whether a buffer of `len` floats holds `count` vertices of `stride` floats, the last one
/// needing only its first 3.
pub(crate) fn check_strided(len: usize, stride: usize, count: usize) -> Result<(), StepError> {
    if stride < 3 {
        return Err(StepError::Stride);
    }
    let need = match count.checked_sub(1) {
        None => 0,
        Some(last) => last
            .checked_mul(stride)
            .and_then(|x| x.checked_add(3))
            .ok_or(StepError::PositionsLength)?,
    };
    if len < need {
        return Err(StepError::PositionsLength);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::check_strided;
    use crate::StepError;

    #[test]
    fn strided_lengths() {
        assert_eq!(check_strided(0, 3, 0), Ok(()));
        assert_eq!(check_strided(3, 3, 1), Ok(()));
        assert_eq!(check_strided(2, 3, 1), Err(StepError::PositionsLength));
        // Two vertices of stride 8: the second needs only its first 3 floats.
        assert_eq!(check_strided(11, 8, 2), Ok(()));
        assert_eq!(check_strided(10, 8, 2), Err(StepError::PositionsLength));
        assert_eq!(check_strided(100, 2, 2), Err(StepError::Stride));
        assert_eq!(
            check_strided(usize::MAX, usize::MAX, 3),
            Err(StepError::PositionsLength)
        );
    }
}
