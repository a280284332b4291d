//! Discriminative feature I, the geodesic (paper §3.3): the length of the shortest path along
//! mesh edges from a node to its nearest anchor, by multi-source Dijkstra, divided by the
//! largest such length so that g ∈ [0, 1] (anchors have g = 0).

use super::FeatureError;
use deepwarp_fem::mesh::topology::adjacency_from_edges;
use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;

/// A heap entry ordered by distance (then node, so ties pop deterministically).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry(f64, usize);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0).then(self.1.cmp(&other.1))
    }
}

/// Shortest edge-path length from every node to the nearest of `anchors` (positions and
/// edges as given; the caller passes unit-sphere positions), unnormalised.
///
/// # Errors
/// [`FeatureError::NoAnchor`] if `anchors` is empty; [`FeatureError::Unreachable`] for a
/// node in a part of the mesh that no anchor connects to.
pub fn path_lengths(
    positions: &[[f64; 3]],
    edges: &[[usize; 2]],
    anchors: &[usize],
) -> Result<Vec<f64>, FeatureError> {
    if anchors.is_empty() {
        return Err(FeatureError::NoAnchor);
    }
    let n = positions.len();
    let (offsets, adjacency) = adjacency_from_edges(n, edges);
    let mut dist = vec![f64::INFINITY; n];
    let mut heap = BinaryHeap::new();
    for &a in anchors {
        dist[a] = 0.0;
        heap.push(Reverse(Entry(0.0, a)));
    }
    while let Some(Reverse(Entry(d, i))) = heap.pop() {
        if d > dist[i] {
            continue; // a stale entry: i was reached more cheaply since
        }
        for &k in &adjacency[offsets[i]..offsets[i + 1]] {
            let nd = d + distance(positions[i], positions[k]);
            if nd < dist[k] {
                dist[k] = nd;
                heap.push(Reverse(Entry(nd, k)));
            }
        }
    }
    if let Some(node) = dist.iter().position(|d| !d.is_finite()) {
        return Err(FeatureError::Unreachable { node });
    }
    Ok(dist)
}

/// g = path length / max path length ∈ [0, 1]; all zeros if every node is an anchor.
pub fn normalise(lengths: &[f64]) -> Vec<f64> {
    let max = lengths.iter().copied().fold(0.0, f64::max);
    if max > 0.0 {
        lengths.iter().map(|l| l / max).collect()
    } else {
        vec![0.0; lengths.len()]
    }
}

pub(super) fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_on_a_square_with_a_diagonal() {
        // 0-1-2-3 around a unit square plus the diagonal 0-2; anchor 0.
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let e = [[0, 1], [1, 2], [2, 3], [0, 3], [0, 2]];
        let d = path_lengths(&p, &e, &[0]).unwrap();
        assert_eq!(d, vec![0.0, 1.0, 2f64.sqrt(), 1.0]);
        assert_eq!(normalise(&d)[2], 1.0);
        // Two anchors: the minimum over them.
        let d = path_lengths(&p, &e, &[1, 3]).unwrap();
        assert_eq!(d, vec![1.0, 0.0, 1.0, 0.0]);
    }

    #[test]
    fn disconnected_or_unanchored_is_an_error() {
        let p = [[0.0; 3], [1.0, 0.0, 0.0], [5.0, 0.0, 0.0]];
        assert!(matches!(
            path_lengths(&p, &[[0, 1]], &[0]),
            Err(FeatureError::Unreachable { node: 2 })
        ));
        assert!(matches!(
            path_lengths(&p, &[[0, 1]], &[]),
            Err(FeatureError::NoAnchor)
        ));
    }
}
