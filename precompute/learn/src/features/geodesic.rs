//! Discriminative feature I, the geodesic (paper §3.3): the length of the shortest path along
//! mesh edges from a node to its nearest anchor, by multi-source Dijkstra, divided by the
//! largest such length so that g ∈ [0, 1] (anchors have g = 0); and the hold ([`hold`]),
//! which says how evenly a node is held by two anchor groups. Both come from one labelled
//! Dijkstra ([`group_lengths`]).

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

/// The edge-path lengths `[l₁, l₂]` from every node to its nearest and its second-nearest
/// anchor group ([`anchor_groups`]; positions and edges as given, the caller passes unit-sphere
/// positions), unnormalised; l₂ = ∞ where only one group exists. One Dijkstra from every
/// anchor at once, each heap entry labelled with its anchor's group, settles each node at most
/// twice, once per distinct group: the first settlement is the plain multi-source distance.
///
/// # Errors
/// [`FeatureError::NoAnchor`] if `anchors` is empty; [`FeatureError::Unreachable`] for a
/// node in a part of the mesh that no anchor connects to.
pub fn group_lengths(
    positions: &[[f64; 3]],
    edges: &[[usize; 2]],
    anchors: &[usize],
) -> Result<Vec<[f64; 2]>, FeatureError> {
    if anchors.is_empty() {
        return Err(FeatureError::NoAnchor);
    }
    let n = positions.len();
    let (offsets, adjacency) = adjacency_from_edges(n, edges);
    let groups = anchor_groups(&offsets, &adjacency, anchors);
    // Per node its settled (length, group) pairs, nearest first.
    let mut settled: Vec<Vec<(f64, usize)>> = vec![Vec::new(); n];
    let mut heap = BinaryHeap::new();
    for (&a, &g) in anchors.iter().zip(&groups) {
        heap.push(Reverse(Labelled(Entry(0.0, a), g)));
    }
    while let Some(Reverse(Labelled(Entry(d, i), g))) = heap.pop() {
        let s = &mut settled[i];
        if s.len() == 2 || s.iter().any(|&(_, h)| h == g) {
            continue; // stale: i already has this group, or both of its nearest
        }
        s.push((d, g));
        for &k in &adjacency[offsets[i]..offsets[i + 1]] {
            let t = &settled[k];
            if t.len() < 2 && t.iter().all(|&(_, h)| h != g) {
                let nd = d + distance(positions[i], positions[k]);
                heap.push(Reverse(Labelled(Entry(nd, k), g)));
            }
        }
    }
    settled
        .iter()
        .enumerate()
        .map(|(node, s)| match s.as_slice() {
            [] => Err(FeatureError::Unreachable { node }),
            [(l1, _)] => Ok([*l1, f64::INFINITY]),
            [(l1, _), (l2, _), ..] => Ok([*l1, *l2]),
        })
        .collect()
}

/// The anchor groups: the connected components of the anchored nodes, two anchors being
/// connected when a mesh edge joins them (`offsets`, `adjacency`: the CSR adjacency of
/// `adjacency_from_edges`). Returns each anchor's group (`anchors[k]` is in group `out[k]`),
/// numbered 0, 1, … in the order of `anchors`.
pub fn anchor_groups(offsets: &[usize], adjacency: &[usize], anchors: &[usize]) -> Vec<usize> {
    const NONE: usize = usize::MAX;
    let mut slot = vec![NONE; offsets.len().saturating_sub(1)];
    for (k, &a) in anchors.iter().enumerate() {
        slot[a] = k;
    }
    let mut group = vec![NONE; anchors.len()];
    let mut next = 0;
    let mut stack = Vec::new();
    for start in 0..anchors.len() {
        if group[start] != NONE {
            continue;
        }
        group[start] = next;
        stack.push(anchors[start]);
        while let Some(i) = stack.pop() {
            for &k in &adjacency[offsets[i]..offsets[i + 1]] {
                let s = slot[k];
                if s != NONE && group[s] == NONE {
                    group[s] = next;
                    stack.push(k);
                }
            }
        }
        next += 1;
    }
    group
}

/// The hold h = l₁ / l₂ ∈ [0, 1] per node from [`group_lengths`]: 0 on the anchors and
/// everywhere when there is one group (a cantilever; l₂ = ∞), 1 where a node is equally far
/// from two groups (the mid-span of a beam clamped at both ends).
pub fn hold(lengths: &[[f64; 2]]) -> Vec<f64> {
    lengths
        .iter()
        .map(|&[l1, l2]| {
            if l2 > 0.0 && l2.is_finite() {
                l1 / l2
            } else {
                0.0
            }
        })
        .collect()
}

/// A heap entry with the anchor group it came from (ties broken by group, deterministically).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Labelled(Entry, usize);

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
        let nearest = |a: &[usize]| -> Vec<f64> {
            group_lengths(&p, &e, a)
                .unwrap()
                .iter()
                .map(|l| l[0])
                .collect()
        };
        let d = nearest(&[0]);
        assert_eq!(d, vec![0.0, 1.0, 2f64.sqrt(), 1.0]);
        assert_eq!(normalise(&d)[2], 1.0);
        // Two anchors: the minimum over them.
        let d = nearest(&[1, 3]);
        assert_eq!(d, vec![1.0, 0.0, 1.0, 0.0]);
    }

    #[test]
    fn anchor_groups_are_the_connected_anchor_sets() {
        // A path 0-1-2-3-4-5 anchored at 0, 1 (joined) and 4 (alone); 5 anchored, joined to 4.
        let (o, a) = adjacency_from_edges(6, &[[0, 1], [1, 2], [2, 3], [3, 4], [4, 5]]);
        assert_eq!(anchor_groups(&o, &a, &[0, 1, 4, 5]), vec![0, 0, 1, 1]);
        assert_eq!(anchor_groups(&o, &a, &[0, 2, 4]), vec![0, 1, 2]);
    }

    #[test]
    fn hold_on_a_path_is_the_ratio_of_the_two_group_distances() {
        // Nodes at x = 0, 1, …, 6 along a path, both ends anchored.
        let p: Vec<[f64; 3]> = (0..7).map(|i| [f64::from(i), 0.0, 0.0]).collect();
        let e: Vec<[usize; 2]> = (0..6).map(|i| [i, i + 1]).collect();
        let h = hold(&group_lengths(&p, &e, &[0, 6]).unwrap());
        let want = [0.0, 1.0 / 5.0, 2.0 / 4.0, 1.0, 2.0 / 4.0, 1.0 / 5.0, 0.0];
        for (got, want) in h.iter().zip(want) {
            assert!((got - want).abs() < 1e-15, "{h:?}");
        }
        // One group (two joined anchors): no node is held from two sides.
        let one = group_lengths(&p, &e, &[0, 1]).unwrap();
        assert!(one.iter().all(|l| l[1] == f64::INFINITY));
        assert_eq!(hold(&one), vec![0.0; 7]);
        // Three groups: the two nearest count. Node 2 is 2 from 0, 1 from 3 and 4 from 6.
        let h = hold(&group_lengths(&p, &e, &[0, 3, 6]).unwrap());
        assert!((h[2] - 0.5).abs() < 1e-15, "{h:?}");
    }

    #[test]
    fn disconnected_or_unanchored_is_an_error() {
        let p = [[0.0; 3], [1.0, 0.0, 0.0], [5.0, 0.0, 0.0]];
        assert!(matches!(
            group_lengths(&p, &[[0, 1]], &[0]),
            Err(FeatureError::Unreachable { node: 2 })
        ));
        assert!(matches!(
            group_lengths(&p, &[[0, 1]], &[]),
            Err(FeatureError::NoAnchor)
        ));
    }
}
