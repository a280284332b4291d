//! The inverse of [`ModalAsset::to_bytes`]: a `.dwa` file back into the host's description,
//! so host tools can derive variants of an asset (e.g. `deepwarp stress` scales every λ_j to
//! emulate a stiffer material) without the mesh.
//!
//! The bytes are first loaded by the runtime this crate links (every check of
//! `deepwarp_runtime::Scene::load_with_net`), then read section by section in the layout of
//! `deepwarp_runtime::asset`. Every `f32` widens to `f64` exactly, so re-encoding a decoded
//! asset reproduces the input bytes (damping comes back as [`Damping::PerMode`], which
//! encodes the same `c_j`).

use deepwarp_runtime::asset::{
    Header, NET_FLOATS_PER_NODE, NET_SCALARS, NetExtension, PREAMBLE_LEN, flags,
};
use deepwarp_runtime::{LoadError, inspect};

use super::{AssetError, Damping, ModalAsset, NetSection, StencilData, validate};

/// Little-endian reader over the arrays; the runtime has already proven the lengths.
struct Cursor<'b> {
    rest: &'b [u8],
}

impl<'b> Cursor<'b> {
    fn take(&mut self, n: usize) -> Result<&'b [u8], AssetError> {
        let (head, tail) = self
            .rest
            .split_at_checked(n)
            .ok_or(AssetError::Rejected(LoadError::Truncated))?;
        self.rest = tail;
        Ok(head)
    }

    fn reals(&mut self, n: usize) -> Result<Vec<f64>, AssetError> {
        Ok(self
            .take(4 * n)?
            .chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]])))
            .collect())
    }

    fn triples(&mut self, n: usize) -> Result<Vec<[f64; 3]>, AssetError> {
        Ok(self
            .reals(3 * n)?
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect())
    }

    fn indices(&mut self, n: usize) -> Result<Vec<usize>, AssetError> {
        Ok(self
            .take(4 * n)?
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as usize)
            .collect())
    }
}

/// The encoded length of `header` (postcard varints are canonical, so re-encoding the decoded
/// header gives the bytes that were read).
fn header_len(header: &Header) -> Result<usize, AssetError> {
    let mut buf = [0u8; Header::MAX_ENCODED_LEN];
    header
        .encode(&mut buf)
        .map(|b| b.len())
        .ok_or(AssetError::TooLarge("header"))
}

impl ModalAsset {
    /// Decodes an asset written by [`ModalAsset::to_bytes`] (and accepted by the runtime).
    ///
    /// # Errors
    /// [`AssetError::Rejected`] with the runtime's [`LoadError`] for any invalid asset.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, AssetError> {
        validate(bytes)?;
        let header = inspect(bytes).map_err(AssetError::Rejected)?.header;
        let (n, n_out, r, e) = (
            header.stored_nodes as usize,
            header.output_nodes as usize,
            header.modes as usize,
            header.stencil_entries as usize,
        );
        let has_stencil = header.flags & flags::STENCIL != 0;
        let has_net = header.flags & flags::NET != 0;
        let meta_len = header.metadata_bytes as usize;
        let payload = bytes
            .get(PREAMBLE_LEN..)
            .ok_or(AssetError::Rejected(LoadError::Truncated))?;
        let mut at = header_len(&header)?;
        // Everything but the network's bytes has a size fixed by the counts.
        let floats = 2 * r + 3 * n * r + 3 * r + n + 3 * n + 3 * e;
        let index_words = n + n_out + if has_stencil { n + 1 + e } else { 0 };
        let net_floats = if has_net {
            NET_SCALARS + NET_FLOATS_PER_NODE * n
        } else {
            0
        };
        let fixed = 4 * (floats + index_words + net_floats);
        let network_len = if has_net {
            // payload = header + extension + fixed + network + metadata, the extension being
            // the varint of the network's length: exactly one length is consistent.
            let rest = payload
                .len()
                .checked_sub(at + fixed + meta_len)
                .ok_or(AssetError::Rejected(LoadError::Truncated))?;
            let mut found = None;
            for ext_len in 1..=NetExtension::MAX_ENCODED_LEN.min(rest) {
                let network_bytes = u32::try_from(rest - ext_len)
                    .map_err(|_| AssetError::TooLarge("network bytes"))?;
                let mut buf = [0u8; NetExtension::MAX_ENCODED_LEN];
                let enc = NetExtension { network_bytes }
                    .encode(&mut buf)
                    .ok_or(AssetError::TooLarge("network"))?;
                if enc.len() == ext_len && payload.get(at..at + ext_len) == Some(&*enc) {
                    found = Some((ext_len, rest - ext_len));
                }
            }
            let (ext_len, len) = found.ok_or(AssetError::Rejected(LoadError::BadHeader))?;
            at += ext_len;
            len
        } else {
            0
        };
        let mut c = Cursor {
            rest: payload
                .get(at..)
                .ok_or(AssetError::Rejected(LoadError::Truncated))?,
        };
        let eigenvalues = c.reals(r)?;
        let damping = Damping::PerMode(c.reals(r)?);
        let mode_rows = c.reals(3 * n * r)?;
        let proj = c.reals(3 * r)?;
        let uniform_projection = [
            proj[..r].to_vec(),
            proj[r..2 * r].to_vec(),
            proj[2 * r..].to_vec(),
        ];
        let masses = c.reals(n)?;
        let rest_positions = c.triples(n)?;
        let weights = if has_stencil {
            c.triples(e)?
        } else {
            Vec::new()
        };
        let node_ids = c.indices(n)?;
        let output_nodes = c.indices(n_out)?;
        let stencil = if has_stencil {
            let offsets = c.indices(n + 1)?;
            let neighbours = c.indices(e)?;
            Some(StencilData {
                offsets,
                neighbours,
                weights,
            })
        } else {
            None
        };
        let net = if has_net {
            let s = c.reals(NET_SCALARS)?;
            let rest_unit = c.triples(n)?;
            let geodesic = c.reals(n)?;
            let nearest_anchor = c.triples(n)?;
            let network = c.take(network_len)?.to_vec();
            Some(NetSection {
                sphere_center: [s[0], s[1], s[2]],
                sphere_radius: s[3],
                anchor_centroid: [s[4], s[5], s[6]],
                poisson: s[7],
                rest_unit,
                geodesic,
                nearest_anchor,
                network,
            })
        } else {
            None
        };
        let metadata = c.take(meta_len)?.to_vec();
        if !c.rest.is_empty() {
            return Err(AssetError::Rejected(LoadError::TrailingBytes));
        }
        Ok(ModalAsset {
            eigenvalues,
            damping,
            mode_rows,
            uniform_projection,
            masses,
            rest_positions,
            node_ids,
            output_nodes,
            stencil,
            warping: header.flags & flags::WARPING != 0,
            net,
            metadata,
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
        assert!(matches!(
            ModalAsset::from_bytes(&bytes),
            Err(AssetError::Rejected(LoadError::ChecksumMismatch))
        ));
        assert!(ModalAsset::from_bytes(&bytes[..10]).is_err());
    }
}
