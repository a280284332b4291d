//! The inverse of [`ModalAsset::to_bytes`]: a `.dwa` file back into the host's description,
//! so host tools can derive variants of an asset (e.g. `deepwarp stress` scales every λ_j to
//! emulate a stiffer material) without the mesh.
//!
//! The bytes are loaded by the runtime this crate links (every check of
//! `deepwarp_runtime::Model::from_bytes`), then each section is read through the model's
//! accessors. Every `f32` widens to `f64` exactly, so re-encoding a decoded asset reproduces
//! the input bytes (damping comes back as [`Damping::PerMode`], which encodes the same `c_j`).
//! The embedded network is written back as a `.dwn` file from the layers the runtime holds
//! (its host-only training metadata is not part of an asset).

use deepwarp_runtime::net::{INPUTS, LayerWeights, Net, OUTPUTS};
use deepwarp_runtime::{LoadError, Model};

use super::{AssetError, Damping, ModalAsset, NetSection, RenderSection, StencilData, load};
use crate::net::{self, NetFile, NetLayer, NetNormalisation};

fn widen(xs: &[f32]) -> Vec<f64> {
    xs.iter().copied().map(f64::from).collect()
}

fn triples(xs: &[f32]) -> Vec<[f64; 3]> {
    xs.chunks_exact(3)
        .map(|c| [c[0].into(), c[1].into(), c[2].into()])
        .collect()
}

fn indices(xs: &[u32]) -> Vec<usize> {
    xs.iter().map(|&i| i as usize).collect()
}

fn quads(xs: &[u32]) -> Vec<[usize; 4]> {
    xs.chunks_exact(4)
        .map(|c| [0, 1, 2, 3].map(|k| c[k] as usize))
        .collect()
}

/// The runtime's network as a host [`NetFile`]: layers back to row-major.
fn net_file(net: &Net<'_>) -> Result<NetFile, AssetError> {
    let bad = || AssetError::Rejected(LoadError::BadHeader);
    let mut layers = Vec::new();
    for view in (0..).map_while(|i| net.layer(i)) {
        let (n_in, n_out) = (view.inputs, view.outputs);
        let row_major = |o: usize, j: usize| j * n_out + o;
        let order = || (0..n_out).flat_map(move |o| (0..n_in).map(move |j| row_major(o, j)));
        let weights = match view.weights {
            LayerWeights::F32(w) => net::LayerWeights::F32(order().map(|i| w[i]).collect()),
            LayerWeights::I16(w) => net::LayerWeights::I16 {
                q: order().map(|i| w[i]).collect(),
                scales: view.scales.to_vec(),
            },
            LayerWeights::I8(w) => net::LayerWeights::I8 {
                q: order().map(|i| w[i]).collect(),
                scales: view.scales.to_vec(),
            },
            #[allow(unreachable_patterns)]
            _ => return Err(bad()),
        };
        layers.push(NetLayer {
            inputs: n_in,
            outputs: n_out,
            weights,
            biases: view.biases.to_vec(),
        });
    }
    let f = net.normalisation();
    let take = |at: usize, n: usize| f.get(at..at + n).ok_or_else(bad);
    let arr7 = |at| -> Result<[f32; INPUTS], AssetError> {
        take(at, INPUTS)?.try_into().map_err(|_| bad())
    };
    let arr3 = |at| -> Result<[f32; OUTPUTS], AssetError> {
        take(at, OUTPUTS)?.try_into().map_err(|_| bad())
    };
    let norm = NetNormalisation {
        input_mean: arr7(0)?,
        input_std: arr7(INPUTS)?,
        feature_min: arr7(2 * INPUTS)?,
        feature_max: arr7(3 * INPUTS)?,
        output_mean: arr3(4 * INPUTS)?,
        output_std: arr3(4 * INPUTS + OUTPUTS)?,
        output_bound: take(4 * INPUTS + 2 * OUTPUTS, 1)?[0],
    };
    Ok(NetFile {
        material: net.material(),
        base: net.base(),
        norm,
        layers,
        metadata: Vec::new(),
    })
}

impl ModalAsset {
    /// Decodes an asset written by [`ModalAsset::to_bytes`] (and accepted by the runtime).
    ///
    /// # Errors
    /// [`AssetError::Rejected`] with the runtime's [`LoadError`] for any invalid asset.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, AssetError> {
        let owned = load(bytes)?;
        Self::from_model(&owned.model())
    }

    /// The host description of a loaded model.
    ///
    /// # Errors
    /// [`AssetError::Rejected`] if the embedded network cannot be written back.
    pub fn from_model(m: &Model<'_>) -> Result<Self, AssetError> {
        let r = m.mode_count();
        let proj = widen(m.uniform_projection());
        let stencil = m.stencil().map(|st| StencilData {
            offsets: indices(st.offsets),
            neighbours: indices(st.neighbours),
            weights: triples(st.weights),
        });
        let net = match (m.net(), m.net_node_data()) {
            (Some(n), Some(d)) => Some(NetSection {
                sphere_center: d.center.map(f64::from),
                sphere_radius: d.radius.into(),
                anchor_centroid: d.centroid.map(f64::from),
                poisson: d.poisson.into(),
                rest_unit: triples(d.rest_unit),
                geodesic: widen(d.geodesic),
                nearest_anchor: triples(d.nearest_anchor),
                hold: widen(d.hold),
                network: net_file(n)?
                    .to_bytes()
                    .map_err(|_| AssetError::Rejected(LoadError::BadHeader))?,
            }),
            _ => None,
        };
        Ok(ModalAsset {
            eigenvalues: widen(m.eigenvalues()),
            damping: Damping::PerMode(widen(m.damping())),
            mode_rows: {
                let rows = m.phi_rows();
                (0..rows.len())
                    .map(|i| f64::from(rows.get(i).unwrap_or(0.0)))
                    .collect()
            },
            uniform_projection: [
                proj[..r].to_vec(),
                proj[r..2 * r].to_vec(),
                proj[2 * r..].to_vec(),
            ],
            masses: widen(m.masses()),
            rest_positions: triples(m.rest_positions()),
            node_ids: indices(m.node_ids()),
            output_nodes: indices(m.output_nodes()),
            stencil,
            warping: m.uses_warping(),
            net,
            render: m.render_mesh().map(|r| RenderSection {
                rest_positions: triples(r.rest_positions),
                nodes: quads(r.nodes),
                weights: r
                    .weights
                    .chunks_exact(4)
                    .map(|c| [0, 1, 2, 3].map(|k| f64::from(c[k])))
                    .collect(),
                triangles: indices(r.triangles)
                    .chunks_exact(3)
                    .map(|t| [t[0], t[1], t[2]])
                    .collect(),
            }),
            deformation_damping: m
                .deformation_damping()
                .chunks_exact(3)
                .map(|c| [0, 1, 2].map(|k| f64::from(c[k])))
                .collect(),
            period_correction: m
                .period_correction()
                .chunks_exact(3)
                .map(|c| [0, 1, 2].map(|k| f64::from(c[k])))
                .collect(),
            whirl_correction: m
                .whirl_correction()
                .chunks_exact(3)
                .map(|c| [0, 1, 2].map(|k| f64::from(c[k])))
                .collect(),
            metadata: m.metadata().to_vec(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny(stencil: bool) -> ModalAsset {
        ModalAsset {
            eigenvalues: vec![4.0, 9.5],
            damping: Damping::Rayleigh {
                alpha: 0.1,
                beta: 0.01,
            },
            mode_rows: (0..3 * 5 * 2).map(|k| 0.1 * k as f64 - 0.7).collect(),
            uniform_projection: [vec![1.0, 0.0], vec![0.0, 1.0], vec![0.5, 0.25]],
            masses: vec![1.0, 2.0, 0.5, 0.5, 1.5],
            rest_positions: vec![
                [0.0; 3],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 1.0, 1.0],
            ],
            node_ids: vec![7, 9, 3, 4, 11],
            output_nodes: vec![0, 4],
            stencil: stencil.then(|| StencilData {
                offsets: vec![0, 3, 3, 3, 3, 3],
                neighbours: vec![1, 2, 3],
                weights: vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            }),
            warping: stencil,
            net: None,
            render: None,
            deformation_damping: Vec::new(),
            period_correction: Vec::new(),
            whirl_correction: Vec::new(),
            metadata: b"{\"young\":1e5}".to_vec(),
        }
    }

    #[test]
    fn decoding_then_encoding_reproduces_the_bytes() {
        for stencil in [false, true] {
            let bytes = tiny(stencil).to_bytes().unwrap();
            let back = ModalAsset::from_bytes(&bytes).unwrap();
            assert_eq!(back.to_bytes().unwrap(), bytes, "stencil {stencil}");
            assert_eq!(back.eigenvalues, vec![4.0, 9.5]);
            assert_eq!(back.node_ids, vec![7, 9, 3, 4, 11]);
            assert_eq!(back.metadata, b"{\"young\":1e5}");
            assert_eq!(back.warping, stencil);
        }
    }

    #[test]
    fn corrupt_bytes_are_rejected() {
        let mut bytes = tiny(true).to_bytes().unwrap();
        let last = bytes.len() - 20;
        bytes[last] ^= 1;
        // (the metadata section is last; the CRC covers it too)
        assert!(matches!(
            ModalAsset::from_bytes(&bytes),
            Err(AssetError::Rejected(LoadError::ChecksumMismatch))
        ));
        assert!(ModalAsset::from_bytes(&bytes[..10]).is_err());
    }
}
