//! The scalar reference for [`super::correct`]: node by node through the per-node path of
//! `crate::correction` (`align`, [`Net::forward`], `to_world`), i.e. `correct_node` given w
//! instead of its stencil, and returning δu instead of ũ + δu. It is the oracle of the
//! batched path and its benchmark baseline.

use super::BatchError;
use crate::Real;
use crate::correction::{align, to_world};
use crate::net::{Net, OUTPUTS};

/// One node's δu, 0 if a feature or frame entry is not finite.
#[inline]
fn node(
    net: &Net<'_>,
    radius: Real,
    poisson: Real,
    ut: &[Real],
    w: &[Real],
    gh: &[Real],
    pd: &[Real],
) -> [Real; 3] {
    let three = |s: &[Real]| match s {
        [a, b, c] => [*a, *b, *c],
        _ => [0.0; 3],
    };
    let u = three(ut).map(|x| x / radius);
    let (q, [un, wn, angle]) = align(u, three(w));
    let pair = |s: &[Real]| match s {
        [a, b] => (*a, *b),
        _ => (0.0, 0.0),
    };
    let ((g, h), (p, d)) = (pair(gh), pair(pd));
    let f = [un, wn, angle, g, p, d, poisson, h];
    if !(f.iter().all(|x| x.is_finite()) && q.iter().flatten().all(|x| x.is_finite())) {
        return [0.0; 3];
    }
    let mut delta = [0.0; OUTPUTS];
    if net.forward(&f, &mut delta).is_err() {
        return [0.0; 3];
    }
    to_world(radius, &q, delta)
}

/// [`super::correct`] node by node with the scalar path (module doc): the same arguments, the
/// same results up to the batched path's atan2 (≤ 3e-7 rad apart in the angle feature).
///
/// # Errors
/// [`BatchError::Length`] if the slices disagree in node count; `du` is then untouched.
#[allow(clippy::too_many_arguments)]
pub fn correct_scalar(
    net: &Net<'_>,
    radius: Real,
    poisson: Real,
    u: &[Real],
    w: &[Real],
    gh: &[Real],
    pd: &[Real],
    du: &mut [Real],
) -> Result<(), BatchError> {
    super::check_lengths(u, w, gh, pd, du)?;
    let nodes = u
        .chunks_exact(3)
        .zip(w.chunks_exact(3))
        .zip(gh.chunks_exact(2))
        .zip(pd.chunks_exact(2));
    for ((((u, w), gh), pd), du) in nodes.zip(du.chunks_exact_mut(3)) {
        du.copy_from_slice(&node(net, radius, poisson, u, w, gh, pd));
    }
    if net.base() == crate::net::CorrectionBase::ModalWarping {
        super::add_modal_warping(u, w, du);
    }
    Ok(())
}
