//! Model, State and the writer: exact lengths, determinism, borrowing in place, the state's
//! budget and identity; every malformed file is a `LoadError`, never a panic.

extern crate std;

use std::boxed::Box;
use std::vec;
use std::vec::Vec;

use super::*;
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
use crate::net::CorrectionBase;
use crate::{Load, StepError};

/// A small deterministic generator (64-bit LCG, top bits).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 40) as f32) / ((1u64 << 24) as f32)
    }

    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }

    fn index(&mut self, n: usize) -> usize {
        ((self.next() * n as f32) as usize).min(n - 1)
    }
}

/// Network weight kinds the tests can build (`.dwn` tags).
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(dead_code)]
pub(super) enum Kind {
    F32 = 0,
    I16 = 1,
    I8 = 2,
}

/// The arrays of one synthetic asset, independent of either format.
pub(super) struct Content {
    warping: bool,
    stencil: bool,
    net: Option<Kind>,
    eigenvalues: Vec<f32>,
    damping: Vec<f32>,
    mode_rows: Vec<f32>,
    projection: Vec<f32>,
    masses: Vec<f32>,
    rest: Vec<f32>,
    node_ids: Vec<u32>,
    output: Vec<u32>,
    offsets: Vec<u32>,
    neighbours: Vec<u32>,
    weights: Vec<f32>,
    net_scalars: [f32; 8],
    rest_unit: Vec<f32>,
    geodesic: Vec<f32>,
    nearest: Vec<f32>,
    hold: Vec<f32>,
    dwn: Vec<u8>,
    metadata: Vec<u8>,
    render: Option<RenderContent>,
}

/// A render mesh of V = 9 vertices over the output nodes: random rest positions, four
/// distinct output nodes per vertex with weights (some negative) summing to 1, T = 5
/// triangles.
struct RenderContent {
    weights: Vec<f32>,
    nodes: Vec<u32>,
    rest: Vec<f32>,
    triangles: Vec<u32>,
}

impl RenderContent {
    fn new(rng: &mut Rng, outputs: usize) -> Self {
        let v = 9;
        let (mut weights, mut nodes) = (Vec::new(), Vec::new());
        for i in 0..v {
            let w: [f32; 3] = [
                rng.range(-0.1, 0.5),
                rng.range(-0.1, 0.5),
                rng.range(0.0, 0.3),
            ];
            weights.extend_from_slice(&w);
            weights.push(1.0 - w.iter().sum::<f32>());
            let first = (3 * i) % outputs;
            nodes.extend((0..4).map(|k| ((first + k) % outputs) as u32));
        }
        let rest = (0..3 * v).map(|_| rng.range(-1.0, 1.0)).collect();
        let triangles = (0..15).map(|_| rng.index(v) as u32).collect();
        Self {
            weights,
            nodes,
            rest,
            triangles,
        }
    }

    fn mesh(&self) -> RenderMesh<'_> {
        RenderMesh {
            weights: &self.weights,
            nodes: &self.nodes,
            rest_positions: &self.rest,
            triangles: &self.triangles,
        }
    }
}

#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
const SIZES: [usize; 4] = [crate::net::INPUTS, 16, 16, 3];

/// Without a network feature there is no `.dwn` writer to call (and no test asks for one).
#[cfg(not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")))]
fn dwn(_: &mut Rng, _: Kind) -> Vec<u8> {
    Vec::new()
}

/// A `.dwn` file of `kind` with random weights (row-major per layer, as the host writes).
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
fn dwn(rng: &mut Rng, kind: Kind) -> Vec<u8> {
    use crate::net::{NetHeader, net_preamble};
    let mut sizes = [0u16; 9];
    for (s, &n) in sizes.iter_mut().zip(&SIZES) {
        *s = n as u16;
    }
    let header = NetHeader {
        kind: kind as u8,
        material: 2,
        layers: (SIZES.len() - 1) as u8,
        sizes,
        metadata_bytes: 3,
        base: 0,
    };
    let mut payload = vec![0u8; NetHeader::MAX_ENCODED_LEN];
    let n = header.encode(&mut payload).unwrap().len();
    payload.truncate(n);
    let put = |p: &mut Vec<u8>, x: f32| p.extend_from_slice(&x.to_le_bytes());
    // μ_in, σ_in, f_min, f_max, μ_out, σ_out, B.
    use crate::net::INPUTS;
    for _ in 0..INPUTS {
        put(&mut payload, rng.range(-0.2, 0.2));
    }
    for _ in 0..INPUTS {
        put(&mut payload, rng.range(0.5, 2.0));
    }
    for _ in 0..INPUTS {
        put(&mut payload, -4.0);
    }
    for k in 0..INPUTS {
        put(&mut payload, if k == 0 { 20.0 } else { 4.0 });
    }
    for _ in 0..3 {
        put(&mut payload, rng.range(-0.05, 0.05));
    }
    for _ in 0..3 {
        put(&mut payload, rng.range(0.05, 0.2));
    }
    put(&mut payload, 1.5);
    for w in SIZES.windows(2) {
        let (n_in, n_out) = (w[0], w[1]);
        for _ in 0..n_in * n_out {
            match kind {
                Kind::F32 => put(&mut payload, rng.range(-0.6, 0.6)),
                Kind::I16 => {
                    let q = rng.range(-32767.0, 32767.0) as i16;
                    payload.extend_from_slice(&q.to_le_bytes());
                }
                Kind::I8 => {
                    let q = rng.range(-127.0, 127.0) as i8;
                    payload.extend_from_slice(&q.to_le_bytes());
                }
            }
        }
        if kind != Kind::F32 {
            let qmax = if kind == Kind::I16 { 32767.0 } else { 127.0 };
            for _ in 0..n_out {
                put(&mut payload, rng.range(0.2, 0.6) / qmax);
            }
        }
        for _ in 0..n_out {
            put(&mut payload, rng.range(-0.3, 0.3));
        }
    }
    payload.extend_from_slice(b"net");
    let mut file = net_preamble(&payload).unwrap().to_vec();
    file.extend_from_slice(&payload);
    file
}

impl Content {
    pub(super) fn new(seed: u64, warping: bool, net: Option<Kind>) -> Self {
        let mut rng = Rng(seed);
        let (r, n, o) = (6usize, 24usize, 10usize);
        let stencil = warping || net.is_some();
        let eigenvalues: Vec<f32> = (0..r).map(|j| 40.0 * (1.0 + j as f32).powi(2)).collect();
        let damping = (0..r).map(|_| rng.range(0.05, 1.5)).collect();
        let mode_rows = (0..3 * n * r).map(|_| rng.range(-0.4, 0.4)).collect();
        let projection = (0..3 * r).map(|_| rng.range(-0.8, 0.8)).collect();
        let masses = (0..n).map(|_| rng.range(0.01, 0.1)).collect();
        let rest: Vec<f32> = (0..3 * n).map(|_| rng.range(-1.0, 1.0)).collect();
        let node_ids = (0..n as u32).map(|i| 3 * i + 1).collect();
        // Output nodes: a scattered subset, every one of which gets a stencil row.
        let output: Vec<u32> = (0..o as u32).map(|k| (k * 7 + 3) % n as u32).collect();
        let (mut offsets, mut neighbours, mut weights) = (vec![0u32], Vec::new(), Vec::new());
        if stencil {
            for i in 0..n {
                // Some non-output nodes get an empty row (no rotation).
                let empty = i % 5 == 4 && !output.contains(&(i as u32));
                let count = if empty { 0 } else { 3 + rng.index(3) };
                for _ in 0..count {
                    let mut k = rng.index(n);
                    if k == i {
                        k = (k + 1) % n;
                    }
                    neighbours.push(k as u32);
                    for _ in 0..3 {
                        weights.push(rng.range(-1.5, 1.5));
                    }
                }
                offsets.push(neighbours.len() as u32);
            }
        } else {
            offsets.clear();
        }
        let center = [0.1, -0.2, 0.05];
        let radius = 1.6;
        let rest_unit = rest
            .chunks_exact(3)
            .flat_map(|x| (0..3).map(move |a| (x[a] - center[a]) / radius))
            .collect();
        let geodesic = (0..n).map(|_| rng.range(0.0, 1.0)).collect();
        let nearest = (0..3 * n).map(|_| rng.range(-0.6, 0.6)).collect();
        let hold = (0..n).map(|_| rng.range(0.0, 1.0)).collect();
        let dwn = match net {
            Some(kind) => dwn(&mut rng, kind),
            None => Vec::new(),
        };
        Self {
            warping,
            stencil,
            net,
            eigenvalues,
            damping,
            mode_rows,
            projection,
            masses,
            rest,
            node_ids,
            output,
            offsets,
            neighbours,
            weights,
            net_scalars: [
                center[0], center[1], center[2], radius, 0.3, -0.9, 0.0, 0.35,
            ],
            rest_unit,
            geodesic,
            nearest,
            hold,
            dwn,
            metadata: b"{\"mesh\":\"synthetic\"}".to_vec(),
            render: None,
        }
    }

    fn writer(&self) -> AssetWriter<'_> {
        let w = AssetWriter::new(
            ModeSections {
                eigenvalues: &self.eigenvalues,
                damping: &self.damping,
                mode_rows: &self.mode_rows,
                uniform_projection: &self.projection,
            },
            NodeSections {
                masses: &self.masses,
                rest_positions: &self.rest,
                node_ids: &self.node_ids,
                output_nodes: &self.output,
            },
        )
        .warping(self.warping)
        .metadata(&self.metadata);
        let w = if self.stencil {
            w.stencil(Stencil {
                offsets: &self.offsets,
                neighbours: &self.neighbours,
                weights: &self.weights,
            })
        } else {
            w
        };
        let w = match &self.render {
            Some(r) => w.render(r.mesh()),
            None => w,
        };
        match self.net {
            Some(_) => {
                let s = self.net_scalars;
                w.net(NetSections {
                    data: NetNodeData {
                        center: [s[0], s[1], s[2]],
                        radius: s[3],
                        centroid: [s[4], s[5], s[6]],
                        poisson: s[7],
                        rest_unit: &self.rest_unit,
                        geodesic: &self.geodesic,
                        nearest_anchor: &self.nearest,
                        hold: &self.hold,
                    },
                    network: &self.dwn,
                })
            }
            None => w,
        }
    }

    /// The file, in the current format version.
    pub(super) fn v1(&self) -> Vec<u8> {
        let w = self.writer();
        let mut out = vec![0u8; w.encoded_len().unwrap()];
        assert_eq!(w.write(&mut out).unwrap(), out.len());
        out
    }
}

/// Bytes copied to a 16-byte-aligned address (plus `shift`).
pub(super) struct Placed {
    buf: Vec<u8>,
    at: usize,
    len: usize,
}

impl Placed {
    pub(super) fn new(bytes: &[u8], shift: usize) -> Self {
        let mut buf = vec![0u8; bytes.len() + 32];
        let at = buf.as_ptr().align_offset(16) + shift;
        buf[at..at + bytes.len()].copy_from_slice(bytes);
        Self {
            buf,
            at,
            len: bytes.len(),
        }
    }

    pub(super) fn bytes(&self) -> &[u8] {
        &self.buf[self.at..self.at + self.len]
    }
}

fn load(bytes: &[u8]) -> Result<(), LoadError> {
    let placed = Placed::new(bytes, 0);
    Model::from_bytes(placed.bytes()).map(|_| ())
}

/// Recomputes the CRC after a deliberate edit.
fn recrc(bytes: &mut [u8]) {
    let crc = model_crc(bytes);
    bytes[12..16].copy_from_slice(&crc.to_le_bytes());
}

fn put_word(bytes: &mut [u8], at: usize, v: u32) {
    bytes[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

fn get_word(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
}

/// The table entry index of `kind` in a writer's file.
fn entry(bytes: &[u8], kind: SectionKind) -> usize {
    let count = get_word(bytes, 40) as usize;
    (0..count)
        .find(|&i| get_word(bytes, HEADER_LEN + SECTION_ENTRY_LEN * i) == kind as u32)
        .unwrap()
}

fn section_offset(bytes: &[u8], kind: SectionKind) -> usize {
    get_word(
        bytes,
        HEADER_LEN + SECTION_ENTRY_LEN * entry(bytes, kind) + 8,
    ) as usize
}

fn rich(seed: u64) -> Content {
    let net = if cfg!(feature = "net-f32") {
        Some(Kind::F32)
    } else if cfg!(feature = "net-i16") {
        Some(Kind::I16)
    } else if cfg!(feature = "net-i8") {
        Some(Kind::I8)
    } else {
        None
    };
    let mut c = Content::new(seed, cfg!(feature = "warping"), net);
    c.render = Some(RenderContent::new(&mut Rng(seed + 1000), c.output.len()));
    c
}

#[test]
fn writer_length_is_exact_and_output_deterministic() {
    let c = rich(7);
    let w = c.writer();
    let len = w.encoded_len().unwrap();
    let mut a = vec![0xAAu8; len + 5];
    let mut b = vec![0x55u8; len];
    assert_eq!(w.write(&mut a).unwrap(), len);
    assert_eq!(w.write(&mut b).unwrap(), len);
    assert_eq!(&a[..len], &b[..]);
    assert_eq!(&a[len..], &[0xAA; 5]);
    assert_eq!(w.write(&mut b[..len - 1]), Err(WriteError::BufferTooSmall));
    assert_eq!(get_word(&b, 8) as usize, len);
    // Every section 16-byte aligned in the file.
    let count = get_word(&b, 40) as usize;
    for i in 0..count {
        assert_eq!(get_word(&b, HEADER_LEN + SECTION_ENTRY_LEN * i + 8) % 16, 0);
    }
    let nodes = NodeSections {
        masses: &c.masses,
        rest_positions: &c.rest,
        node_ids: &c.node_ids,
        output_nodes: &c.output,
    };
    let short = ModeSections {
        eigenvalues: &c.eigenvalues,
        damping: &c.damping[1..],
        mode_rows: &c.mode_rows,
        uniform_projection: &c.projection,
    };
    assert_eq!(
        AssetWriter::new(short, nodes).encoded_len(),
        Err(WriteError::Shape(SectionKind::Damping))
    );
}

#[test]
fn model_is_copy_send_sync_and_borrows_in_place() {
    fn traits<T: Copy + Send + Sync>() {}
    traits::<Model<'static>>();
    let placed = Placed::new(&rich(8).v1(), 0);
    let model = Model::from_bytes(placed.bytes()).unwrap();
    let range = placed.bytes().as_ptr_range();
    assert!(range.contains(&model.mode_rows().as_ptr().cast()));
    assert!(range.contains(&model.eigenvalues().as_ptr().cast()));
    assert!(range.contains(&model.output_nodes().as_ptr().cast()));
    assert_eq!(model.node_ids()[2], 7);
    assert_eq!(model.crc(), get_word(placed.bytes(), 12));
}

#[test]
fn state_len_stays_within_the_budget() {
    for c in [Content::new(9, false, None), rich(10)] {
        let placed = Placed::new(&c.v1(), 0);
        let m = Model::from_bytes(placed.bytes()).unwrap();
        let (r, ns, no) = (m.mode_count(), m.stored_node_count(), m.output_node_count());
        assert!(
            m.state_len() <= 3 * r + 3 * ns + 2 * no + 1024,
            "{}",
            m.state_len()
        );
    }
}

#[test]
fn misaligned_bytes_are_refused() {
    let bytes = rich(11).v1();
    for shift in [1, 4, 8, 15] {
        let placed = Placed::new(&bytes, shift);
        assert_eq!(
            Model::from_bytes(placed.bytes()).unwrap_err(),
            LoadError::Misaligned
        );
    }
    // copy_aligned repairs it, once.
    let shifted = Placed::new(&bytes, 3);
    let mut storage = vec![0u8; bytes.len() + 15];
    let copy = copy_aligned(shifted.bytes(), &mut storage).unwrap();
    assert!(Model::from_bytes(copy).is_ok());
    let mut small = vec![0u8; bytes.len() - 1];
    assert_eq!(
        copy_aligned(&bytes, &mut small).unwrap_err(),
        LoadError::StorageTooSmall
    );
}

/// An asset linked into the binary, aligned by the wrapper alone (no copy, no `unsafe`).
static EMBEDDED: &Aligned<[u8]> = &Aligned(*include_bytes!("format.rs"));

#[test]
fn include_bytes_wrapper_is_aligned() {
    assert_eq!(EMBEDDED.0.as_ptr() as usize % 16, 0);
    assert!(EMBEDDED.0.starts_with(b"//!"));
    // Not an asset: refused as such, never for its address.
    assert_eq!(
        Model::from_bytes(&EMBEDDED.0).unwrap_err(),
        LoadError::BadMagic
    );
    let buf = Aligned([0u8; 4096]);
    assert_eq!(buf.0.as_ptr() as usize % 16, 0);
}

#[test]
fn truncated_and_extended_files_are_refused() {
    let bytes = rich(12).v1();
    assert_eq!(load(&bytes[..10]).unwrap_err(), LoadError::Truncated);
    assert_eq!(
        load(&bytes[..bytes.len() - 1]).unwrap_err(),
        LoadError::Truncated
    );
    let mut long = bytes.clone();
    long.push(0);
    assert_eq!(load(&long).unwrap_err(), LoadError::TrailingBytes);
    // A consistent file-length field but a table that claims more.
    let mut cut = bytes[..bytes.len() - 16].to_vec();
    let len = cut.len() as u32;
    put_word(&mut cut, 8, len);
    recrc(&mut cut);
    assert_eq!(load(&cut).unwrap_err(), LoadError::BadSectionTable);
}

#[test]
fn header_errors() {
    let bytes = rich(13).v1();
    let mut b = bytes.clone();
    b[0] = b'X';
    assert_eq!(load(&b).unwrap_err(), LoadError::BadMagic);
    let mut b = bytes.clone();
    b[4] = 4;
    assert_eq!(load(&b).unwrap_err(), LoadError::UnsupportedVersion(4));
    // Version 1 (seven network inputs, no hold) is refused, not misread.
    let mut b = bytes.clone();
    b[4] = 1;
    assert_eq!(load(&b).unwrap_err(), LoadError::UnsupportedVersion(1));
    let mut b = bytes.clone();
    let last = b.len() - 1;
    b[last] ^= 1;
    assert_eq!(load(&b).unwrap_err(), LoadError::ChecksumMismatch);
    let mut b = bytes.clone();
    b[36] = 3;
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::UnsupportedPrecision(3));
    let mut b = bytes.clone();
    b[50] = 1;
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadHeader);
    let mut b = bytes.clone();
    put_word(&mut b, 16, 1 << 9);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::UnsupportedFlags(1 << 9));
    // Counts that disagree with the sections.
    let mut b = bytes.clone();
    let r = get_word(&b, 20);
    put_word(&mut b, 20, r + 1);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadCounts);
    let mut b = bytes.clone();
    put_word(&mut b, 28, 0);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadCounts);
}

#[test]
fn section_table_errors() {
    let bytes = rich(14).v1();
    let e = |i: usize| HEADER_LEN + SECTION_ENTRY_LEN * i;
    // Overlap: section 1 starts where section 0 does.
    let mut b = bytes.clone();
    let first = get_word(&b, e(0) + 8);
    put_word(&mut b, e(1) + 8, first);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
    // Misaligned section.
    let mut b = bytes.clone();
    let off = get_word(&b, e(2) + 8);
    put_word(&mut b, e(2) + 8, off + 4);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
    // Out of bounds.
    let mut b = bytes.clone();
    let count = get_word(&b, 40) as usize;
    put_word(&mut b, e(count - 1) + 12, 1 << 30);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
    // A kind listed twice.
    let mut b = bytes.clone();
    put_word(&mut b, e(1), SectionKind::Eigenvalues as u32);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
    // Wrong element type.
    let mut b = bytes.clone();
    put_word(&mut b, e(0) + 4, Element::U32 as u32);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
    // Unknown and reserved kinds.
    for tag in [
        99u32,
        0x104,
        SectionKind::DomainTable as u32,
        SectionKind::InterfaceFrames as u32,
    ] {
        let mut b = bytes.clone();
        put_word(&mut b, e(0), tag);
        recrc(&mut b);
        assert_eq!(load(&b).unwrap_err(), LoadError::UnsupportedSection(tag));
    }
    // Nonzero padding.
    let mut b = bytes.clone();
    let end = get_word(&b, e(0) + 8) + get_word(&b, e(0) + 12);
    if !end.is_multiple_of(16) {
        b[end as usize] = 1;
        recrc(&mut b);
        assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
    }
    // A table that does not fit.
    let mut b = bytes.clone();
    put_word(&mut b, 40, 1 << 20);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::Truncated);
    // Table offset not right after the header.
    let mut b = bytes.clone();
    put_word(&mut b, 44, 80);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
}

#[test]
fn missing_and_excluded_sections() {
    // Stencil flag without the stencil's sections.
    let c = Content::new(15, false, None);
    let mut b = c.v1();
    put_word(&mut b, 16, flags::STENCIL);
    recrc(&mut b);
    assert_eq!(
        load(&b).unwrap_err(),
        LoadError::MissingSection(SectionKind::StencilOffsets)
    );
    // Stencil sections without the flag.
    let mut with = Content::new(16, false, None);
    with.stencil = true;
    with.offsets = (0..=with.masses.len() as u32).map(|_| 0).collect();
    let mut b = with.v1();
    put_word(&mut b, 16, 0);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
}

fn write_reals(bytes: &mut [u8], kind: SectionKind, index: usize, x: f32) {
    let at = section_offset(bytes, kind) + 4 * index;
    bytes[at..at + 4].copy_from_slice(&x.to_le_bytes());
    recrc(bytes);
}

#[test]
fn value_errors() {
    let c = rich(17);
    let bytes = c.v1();
    let n = c.masses.len() as u32;
    let cases: [(SectionKind, usize, f32, LoadError); 7] = [
        (
            SectionKind::ModeRows,
            5,
            f32::NAN,
            LoadError::NonFinite(crate::Section::ModeRows),
        ),
        (
            SectionKind::Masses,
            2,
            f32::INFINITY,
            LoadError::NonFinite(crate::Section::Masses),
        ),
        (
            SectionKind::Masses,
            2,
            -1.0,
            LoadError::Negative(crate::Section::Masses),
        ),
        (
            SectionKind::ModalLaw,
            0,
            -1.0,
            LoadError::Negative(crate::Section::Eigenvalues),
        ),
        (
            SectionKind::ModalLaw,
            c.eigenvalues.len(),
            f32::NAN,
            LoadError::NonFinite(crate::Section::Damping),
        ),
        (
            SectionKind::ModeRows,
            0,
            3e38,
            LoadError::NonFinite(crate::Section::ModeRows),
        ),
        (
            SectionKind::OutputNodes,
            1,
            f32::from_bits(n),
            LoadError::IndexOutOfRange(crate::Section::OutputNodes),
        ),
    ];
    for (kind, index, x, want) in cases {
        let mut b = bytes.clone();
        if kind == SectionKind::ModeRows && x == 3e38 {
            // Two huge entries in one row: the row's absolute sum overflows.
            write_reals(&mut b, kind, 0, x);
            write_reals(&mut b, kind, 1, x);
        } else {
            write_reals(&mut b, kind, index, x);
        }
        assert_eq!(load(&b).unwrap_err(), want, "{kind}");
    }
    if c.stencil {
        let mut b = bytes.clone();
        write_reals(&mut b, SectionKind::StencilNeighbours, 0, f32::from_bits(n));
        assert_eq!(
            load(&b).unwrap_err(),
            LoadError::IndexOutOfRange(crate::Section::StencilNeighbours)
        );
        let mut b = bytes.clone();
        let last = c.masses.len();
        write_reals(&mut b, SectionKind::StencilOffsets, last, f32::from_bits(1));
        assert_eq!(load(&b).unwrap_err(), LoadError::BadStencil);
        let mut b = bytes.clone();
        write_reals(&mut b, SectionKind::StencilWeights, 4, f32::NAN);
        assert_eq!(
            load(&b).unwrap_err(),
            LoadError::NonFinite(crate::Section::StencilWeights)
        );
    }
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    if c.net.is_some() {
        let mut b = bytes.clone();
        write_reals(&mut b, SectionKind::NetGeodesic, 3, f32::NAN);
        assert_eq!(
            load(&b).unwrap_err(),
            LoadError::NonFinite(crate::Section::NetStatic)
        );
        let mut b = bytes.clone();
        write_reals(&mut b, SectionKind::NetHold, 1, f32::INFINITY);
        assert_eq!(
            load(&b).unwrap_err(),
            LoadError::NonFinite(crate::Section::NetStatic)
        );
        let mut b = bytes.clone();
        write_reals(&mut b, SectionKind::NetScalars, 3, 0.0);
        assert_eq!(load(&b).unwrap_err(), LoadError::BadNetwork);
        let mut b = bytes.clone();
        write_reals(&mut b, SectionKind::NetBiases, 0, f32::NAN);
        assert_eq!(load(&b).unwrap_err(), LoadError::BadNetwork);
        let mut b = bytes.clone();
        write_reals(
            &mut b,
            SectionKind::NetNormalisation,
            crate::net::INPUTS,
            0.0,
        ); // σ_in[0]
        assert_eq!(load(&b).unwrap_err(), LoadError::BadNetwork);
        let mut b = bytes.clone();
        write_reals(&mut b, SectionKind::NetShape, 4, f32::from_bits(17)); // first hidden width
        assert_eq!(load(&b).unwrap_err(), LoadError::BadNetwork);
        // An output node without a stencil row.
        let mut b = bytes.clone();
        let k = c.output[0] as usize;
        let lo = c.offsets[k];
        write_reals(
            &mut b,
            SectionKind::StencilOffsets,
            k + 1,
            f32::from_bits(lo),
        );
        let r = load(&b).unwrap_err();
        assert!(r == LoadError::BadStencil, "{r:?}");
    }
}

/// Every single-byte corruption (with and without a repaired CRC) and every truncation is an
/// error value, never a panic.
#[test]
fn corruption_never_panics() {
    let bytes = rich(18).v1();
    for at in 0..bytes.len() {
        for flip in [0x01u8, 0x80, 0xFF] {
            let mut b = bytes.clone();
            b[at] ^= flip;
            let _ = load(&b);
            recrc(&mut b);
            if let Ok(()) = load(&b) {
                // Some edits (a float's low bits) leave a valid model: it must step.
                let placed = Placed::new(&b, 0);
                let m = Model::from_bytes(placed.bytes()).unwrap();
                let mut w = vec![0.0; m.state_len()];
                let mut s = State::new(&m, &prepared(&m), &mut w).unwrap();
                let mut out = vec![0.0; m.output_len()];
                for _ in 0..3 {
                    let _ = m.step(&mut s, 1e-2, Load::uniform([0.0, -9.81, 0.0]), &mut out);
                }
                let mut xyz = vec![0.0; 3 * m.render_vertex_count()];
                if m.render_positions(&out, &mut xyz, 3).is_ok() {
                    let mut n = vec![0.0; xyz.len()];
                    let _ = m.render_normals(&xyz, 3, &mut n, 3);
                }
            }
        }
    }
    for len in 0..bytes.len() {
        assert!(load(&bytes[..len]).is_err());
    }
}

#[test]
fn state_storage_and_identity() {
    let a = Placed::new(&rich(19).v1(), 0);
    let b = Placed::new(&Content::new(20, false, None).v1(), 0);
    let ma = Model::from_bytes(a.bytes()).unwrap();
    let mb = Model::from_bytes(b.bytes()).unwrap();
    let mut short = vec![0.0; ma.state_len() - 1];
    assert_eq!(
        State::new(&ma, &prepared(&ma), &mut short).unwrap_err(),
        LoadError::StorageTooSmall
    );
    let mut words = vec![0.0; ma.state_len() + 8];
    let mut s = State::new(&ma, &prepared(&ma), &mut words).unwrap();
    assert_eq!(s.model_crc(), ma.crc());
    let mut out = vec![0.0; mb.output_len()];
    let g = Load::uniform([0.0, -9.81, 0.0]);
    assert_eq!(
        mb.step(&mut s, 1e-3, g, &mut out),
        Err(StepError::WrongModel)
    );
    assert_eq!(
        mb.step_linear(&mut s, 1e-3, g, &mut out),
        Err(StepError::WrongModel)
    );
    assert_eq!(s.reset(&mb), Err(StepError::WrongModel));
    assert_eq!(s.modal_energy(&mb), Err(StepError::WrongModel));
    let r = mb.mode_count();
    assert_eq!(
        s.set_state(&mb, &vec![0.0; r], &vec![0.0; r], &vec![0.0; r]),
        Err(StepError::WrongModel)
    );
    // Excess storage is left untouched.
    assert!(words[ma.state_len()..].iter().all(|&x| x == 0.0));
}

#[test]
fn bad_step_input_leaves_the_state_unchanged() {
    let placed = Placed::new(&rich(21).v1(), 0);
    let m = Model::from_bytes(placed.bytes()).unwrap();
    let mut words = vec![0.0; m.state_len()];
    let mut s = State::new(&m, &prepared(&m), &mut words).unwrap();
    let mut out = vec![0.0; m.output_len()];
    let g = Load::uniform([0.0, -9.81, 0.0]);
    for _ in 0..20 {
        m.step(&mut s, 1e-3, g, &mut out).unwrap();
    }
    let before = (
        s.q().to_vec(),
        s.velocities().to_vec(),
        s.accelerations().to_vec(),
        s.linear_displacements().to_vec(),
        out.clone(),
    );
    let forces = vec![0.0; m.force_len()];
    let nan = vec![f32::NAN; m.force_len()];
    let huge = vec![3e38; m.force_len()];
    let mut short = vec![0.0; m.output_len() - 1];
    assert_eq!(
        m.step(&mut s, 0.0, g, &mut out),
        Err(StepError::BadTimeStep)
    );
    assert_eq!(
        m.step(&mut s, -1.0, g, &mut out),
        Err(StepError::BadTimeStep)
    );
    assert_eq!(
        m.step(&mut s, f32::NAN, g, &mut out),
        Err(StepError::BadTimeStep)
    );
    assert_eq!(
        m.step(&mut s, 1e-3, Load::uniform([f32::NAN, 0.0, 0.0]), &mut out),
        Err(StepError::NonFiniteLoad)
    );
    assert_eq!(
        m.step(&mut s, 1e-3, Load::forces(&nan), &mut out),
        Err(StepError::NonFiniteLoad)
    );
    assert_eq!(
        m.step(&mut s, 1e-3, Load::forces(&forces[1..]), &mut out),
        Err(StepError::ForceLength)
    );
    assert_eq!(
        m.step(&mut s, 1e-3, g, &mut short),
        Err(StepError::OutputLength)
    );
    assert_eq!(
        m.step(&mut s, 1e-3, Load::uniform([3e38, 3e38, 3e38]), &mut out),
        Err(StepError::Overflow)
    );
    assert_eq!(
        m.step(&mut s, 1e-3, Load::forces(&huge), &mut out),
        Err(StepError::Overflow)
    );
    assert_eq!(s.q(), &before.0[..]);
    assert_eq!(s.velocities(), &before.1[..]);
    assert_eq!(s.accelerations(), &before.2[..]);
    assert_eq!(s.linear_displacements(), &before.3[..]);
    assert_eq!(out, before.4);
    // set_state checks, then reset.
    let r = m.mode_count();
    assert_eq!(
        s.set_state(&m, &vec![0.0; r - 1], &vec![0.0; r], &vec![0.0; r]),
        Err(StepError::StateLength)
    );
    assert_eq!(
        s.set_state(&m, &vec![f32::NAN; r], &vec![0.0; r], &vec![0.0; r]),
        Err(StepError::NonFiniteLoad)
    );
    assert_eq!(
        s.set_state(&m, &vec![3e38; r], &vec![0.0; r], &vec![0.0; r]),
        Err(StepError::Overflow)
    );
    assert_eq!(s.q(), &before.0[..]);
    s.set_state(&m, &before.0, &before.1, &before.2).unwrap();
    assert_eq!(s.linear_displacements(), &before.3[..]);
    s.reset(&m).unwrap();
    assert!(s.q().iter().chain(s.velocities()).all(|&x| x == 0.0));
    assert_eq!(s.modal_energy(&m), Ok(0.0));
}

/// Two states of one model step independently: the model is shared, never written.
#[test]
fn states_share_one_model() {
    let placed = Placed::new(&rich(22).v1(), 0);
    let m = Model::from_bytes(placed.bytes()).unwrap();
    let (mut w1, mut w2) = (vec![0.0; m.state_len()], vec![0.0; m.state_len()]);
    let mut s1 = State::new(&m, &prepared(&m), &mut w1).unwrap();
    let mut s2 = State::new(&m, &prepared(&m), &mut w2).unwrap();
    let (mut o1, mut o2) = (vec![0.0; m.output_len()], vec![0.0; m.output_len()]);
    for _ in 0..50 {
        m.step(&mut s1, 1e-3, Load::uniform([0.0, -9.81, 0.0]), &mut o1)
            .unwrap();
    }
    for k in 0..50 {
        m.step(&mut s2, 1e-3, Load::uniform([0.0, -9.81, 0.0]), &mut o2)
            .unwrap();
        if k == 24 {
            s2.reset(&m).unwrap();
        }
    }
    assert_ne!(o1, o2);
    let mut s3 = State::new(&m, &prepared(&m), &mut w2).unwrap();
    for _ in 0..50 {
        m.step(&mut s3, 1e-3, Load::uniform([0.0, -9.81, 0.0]), &mut o2)
            .unwrap();
    }
    assert_eq!(o1, o2);
}

#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
#[test]
fn the_correction_moves_the_output_and_reports_its_features() {
    let c = rich(23);
    let placed = Placed::new(&c.v1(), 0);
    let m = Model::from_bytes(placed.bytes()).unwrap();
    let mut w1 = vec![0.0; m.state_len()];
    let mut fast = State::new(&m, &prepared(&m), &mut w1).unwrap();
    let mut o1 = vec![0.0; m.output_len()];
    for _ in 0..100 {
        m.step(&mut fast, 1e-3, Load::uniform([0.0, -9.81, 0.0]), &mut o1)
            .unwrap();
    }
    let scale = o1.iter().fold(0.0f32, |a, x| a.max(x.abs()));
    // The correction is not a no-op on this content.
    let mut w3 = vec![0.0; m.state_len()];
    let mut linear = State::new(&m, &prepared(&m), &mut w3).unwrap();
    let mut o3 = vec![0.0; m.output_len()];
    for _ in 0..100 {
        m.step_linear(&mut linear, 1e-3, Load::uniform([0.0, -9.81, 0.0]), &mut o3)
            .unwrap();
    }
    let moved = o1
        .iter()
        .zip(&o3)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(moved > 1e-3 * scale, "correction {moved} vs |u| {scale}");
    assert!(m.correction_features(&fast, 0).is_some());
    assert!(
        m.correction_features(&fast, m.output_node_count())
            .is_none()
    );
    assert_eq!(m.net().map(|n| n.layer_sizes().len()), Some(SIZES.len()));
}

#[cfg(not(feature = "warping"))]
#[test]
fn warping_asset_needs_the_feature() {
    let mut c = Content::new(24, false, None);
    c.stencil = true;
    c.offsets = (0..=c.masses.len() as u32).map(|_| 0).collect();
    c.warping = true;
    assert_eq!(load(&c.v1()).unwrap_err(), LoadError::FeatureDisabled);
}

#[cfg(feature = "alloc")]
#[test]
fn owned_model_and_state() {
    let bytes = rich(25).v1();
    let shifted = Placed::new(&bytes, 5);
    let owned = OwnedModel::from_bytes(shifted.bytes()).unwrap();
    let m = owned.model();
    let placed = Placed::new(&bytes, 0);
    let borrowed = Model::from_bytes(placed.bytes()).unwrap();
    let mut st = OwnedState::new(&m, &prepared(&m)).unwrap();
    let mut words = vec![0.0; borrowed.state_len()];
    let mut s = State::new(&borrowed, &prepared(&borrowed), &mut words).unwrap();
    let (mut o1, mut o2) = (vec![0.0; m.output_len()], vec![0.0; m.output_len()]);
    for _ in 0..30 {
        let g = Load::uniform([1.0, -9.81, 0.0]);
        m.step(&mut st.state(&owned.prepared()), 1e-3, g, &mut o1)
            .unwrap();
        borrowed.step(&mut s, 1e-3, g, &mut o2).unwrap();
    }
    assert_eq!(o1, o2);
    assert_eq!(st.state(&owned.prepared()).q(), s.q());
    assert_eq!(
        OwnedModel::from_bytes(&bytes[1..]).unwrap_err(),
        LoadError::BadMagic
    );
}

#[test]
fn resume_views_the_same_words_again() {
    let a = Placed::new(&rich(26).v1(), 0);
    let b = Placed::new(&Content::new(27, false, None).v1(), 0);
    let m = Model::from_bytes(a.bytes()).unwrap();
    let other = Model::from_bytes(b.bytes()).unwrap();
    let g = Load::uniform([0.5, -9.81, 0.0]);
    let (mut w1, mut w2) = (vec![0.0; m.state_len()], vec![0.0; m.state_len()]);
    let (mut o1, mut o2) = (vec![0.0; m.output_len()], vec![0.0; m.output_len()]);
    let mut s1 = State::new(&m, &prepared(&m), &mut w1).unwrap();
    for _ in 0..40 {
        m.step(&mut s1, 1e-3, g, &mut o1).unwrap();
    }
    State::new(&m, &prepared(&m), &mut w2).unwrap();
    for _ in 0..40 {
        // A fresh view every frame, as a C caller would make.
        let mut s2 = State::resume(&m, &prepared(&m), &mut w2).unwrap();
        m.step(&mut s2, 1e-3, g, &mut o2).unwrap();
    }
    assert_eq!(o1, o2);
    assert_eq!(
        State::resume(&m, &prepared(&m), &mut w2[..10]).unwrap_err(),
        LoadError::StorageTooSmall
    );
    let mut w3 = vec![0.0; other.state_len().max(m.state_len())];
    State::new(&other, &prepared(&other), &mut w3).unwrap();
    assert_eq!(
        State::resume(&m, &prepared(&m), &mut w3).unwrap_err(),
        LoadError::BadState
    );
    let mut bad = w2.clone();
    bad[STATE_HEADER_WORDS] = f32::NAN;
    assert_eq!(
        State::resume(&m, &prepared(&m), &mut bad).unwrap_err(),
        LoadError::BadState
    );
    let mut zero = vec![0.0; m.state_len()];
    assert_eq!(
        State::resume(&m, &prepared(&m), &mut zero).unwrap_err(),
        LoadError::BadState
    );
}

#[test]
fn attach_rewraps_in_constant_time_and_checks_identity() {
    let a = Placed::new(&rich(28).v1(), 0);
    let b = Placed::new(&Content::new(29, false, None).v1(), 0);
    let m = Model::from_bytes(a.bytes()).unwrap();
    let other = Model::from_bytes(b.bytes()).unwrap();
    let g = Load::uniform([0.0, -9.81, 0.3]);
    let (mut w1, mut w2) = (vec![0.0; m.state_len()], vec![0.0; m.state_len()]);
    let (mut o1, mut o2) = (vec![0.0; m.output_len()], vec![0.0; m.output_len()]);
    let mut s1 = State::new(&m, &prepared(&m), &mut w1).unwrap();
    State::new(&m, &prepared(&m), &mut w2).unwrap();
    for _ in 0..40 {
        m.step(&mut s1, 1e-3, g, &mut o1).unwrap();
        let mut s2 = State::attach(&m, &prepared(&m), &mut w2).unwrap();
        m.step(&mut s2, 1e-3, g, &mut o2).unwrap();
    }
    assert_eq!(o1, o2);
    assert_eq!(w1, w2);
    assert_eq!(State::header_crc(&w2), Some(m.crc()));
    assert_eq!(
        State::attach(&m, &prepared(&m), &mut w2[..STATE_HEADER_WORDS]).unwrap_err(),
        LoadError::StorageTooSmall
    );
    // Another model's state, zeroed words and a damaged header carry no identity of `m`.
    let mut w3 = vec![0.0; other.state_len().max(m.state_len())];
    State::new(&other, &prepared(&other), &mut w3).unwrap();
    assert_eq!(State::header_crc(&w3), Some(other.crc()));
    assert_eq!(
        State::attach(&m, &prepared(&m), &mut w3).unwrap_err(),
        LoadError::BadState
    );
    let mut zero = vec![0.0; m.state_len()];
    assert_eq!(State::header_crc(&zero), None);
    assert_eq!(
        State::attach(&m, &prepared(&m), &mut zero).unwrap_err(),
        LoadError::BadState
    );
    for k in 0..STATE_HEADER_WORDS {
        let mut bad = w2.clone();
        bad[k] = 0.5;
        // Words 0-3 and 10 are the identity and the tags; the others are the cached field.
        let refused = State::attach(&m, &prepared(&m), &mut bad).is_err();
        assert_eq!(refused, matches!(k, 0..=3 | 10), "header word {k}");
    }
    assert_eq!(State::header_crc(&[]), None);
}

#[test]
fn output_positions_are_rest_plus_displacement() {
    let a = Placed::new(&rich(30).v1(), 0);
    let m = Model::from_bytes(a.bytes()).unwrap();
    let mut w = vec![0.0; m.state_len()];
    let mut s = State::new(&m, &prepared(&m), &mut w).unwrap();
    let mut u = vec![0.0; m.output_len()];
    for _ in 0..10 {
        m.step(&mut s, 1e-2, Load::uniform([0.0, -9.81, 0.0]), &mut u)
            .unwrap();
    }
    let n = m.output_node_count();
    let stride = 6;
    let mut p = vec![-1.0; (n - 1) * stride + 3];
    m.output_positions(&u, &mut p, stride).unwrap();
    let rest = m.rest_positions();
    for (k, &o) in m.output_nodes().iter().enumerate() {
        for c in 0..3 {
            assert_eq!(p[k * stride + c], rest[3 * o as usize + c] + u[3 * k + c]);
        }
        if k + 1 < n {
            assert_eq!(&p[k * stride + 3..(k + 1) * stride], &[-1.0; 3]);
        }
    }
    let before = p.clone();
    assert_eq!(
        m.output_positions(&u[1..], &mut p, stride),
        Err(StepError::OutputLength)
    );
    assert_eq!(m.output_positions(&u, &mut p, 2), Err(StepError::Stride));
    let short = p.len() - 1;
    assert_eq!(
        m.output_positions(&u, &mut p[..short], stride),
        Err(StepError::PositionsLength)
    );
    assert_eq!(p, before);
}

/// The batched correction (what `Model::step` runs) against the scalar one node at a time
/// (`correction::correct_node`), from the same ũ, for every weight kind built: equal to
/// 1e-6 of the largest |u|. The two differ only by the batched atan2 (≤ 2.7e-7 rad) fed
/// through the network.
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
#[test]
fn batched_correction_matches_the_scalar_one() {
    let kinds = [
        (cfg!(feature = "net-f32"), Kind::F32),
        (cfg!(feature = "net-i16"), Kind::I16),
        (cfg!(feature = "net-i8"), Kind::I8),
    ];
    let bases = [CorrectionBase::Linear, CorrectionBase::ModalWarping];
    for ((_, kind), base) in kinds
        .into_iter()
        .filter(|(on, _)| *on)
        .flat_map(|k| bases.map(|b| (k, b)))
    {
        let mut c = Content::new(21, cfg!(feature = "warping"), Some(kind));
        c.dwn = with_base(&c.dwn, base as u8);
        let placed = Placed::new(&c.v1(), 0);
        let m = Model::from_bytes(placed.bytes()).unwrap();
        let mut words = vec![0.0f32; m.state_len()];
        let mut s = State::new(&m, &prepared(&m), &mut words).unwrap();
        let mut lin = vec![0.0f32; m.output_len()];
        let mut worst = 0.0f32;
        let mut scale = 0.0f32;
        for k in 0..40 {
            let g = [0.5 * (k % 5) as f32, -9.81, 0.2 * (k % 3) as f32];
            m.step_linear(&mut s, 0.01, Load::uniform(g), &mut lin)
                .unwrap();
            let (Some(n), Some(st)) = (&m.net, m.stencil) else {
                panic!("the content has a network and a stencil");
            };
            m.update_field(&mut s, &Load::uniform(g));
            let (mut a, mut b) = (lin.clone(), lin.clone());
            m.correct_scalar(&n.net, n, st, s.u, s.pd, &mut a);
            let wide = crate::batch::WideNet::view(&n.net, s.prepared.wide()).unwrap();
            m.correct_batched(&wide, n, st, m.output_nodes, s.u, s.pd, &mut b);
            for (x, y) in a.iter().zip(&b) {
                worst = worst.max((x - y).abs());
                scale = scale.max(x.abs());
            }
            assert_ne!(a, lin, "the correction does something");
        }
        assert_eq!(m.net.as_ref().map(|n| n.net.base()), Some(base));
        assert!(
            worst <= 1e-6 * scale,
            "{kind:?} {base:?}: {worst:e} vs max |u| {scale:e}"
        );
    }
}

/// `dwn` with its header's base tag set to `base` (payload and preamble rewritten).
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
fn with_base(dwn: &[u8], base: u8) -> Vec<u8> {
    use crate::net::{NET_PREAMBLE_LEN, NetHeader, net_preamble};
    let (mut h, rest) = NetHeader::decode(&dwn[NET_PREAMBLE_LEN..]).unwrap();
    h.base = base;
    let mut buf = [0u8; NetHeader::MAX_ENCODED_LEN];
    let mut payload = h.encode(&mut buf).unwrap().to_vec();
    payload.extend_from_slice(rest);
    let mut out = net_preamble(&payload).unwrap().to_vec();
    out.extend_from_slice(&payload);
    out
}

/// A network's base travels with it into the asset (the header flag), an asset claiming the
/// modal-warping base without a network is refused, and an unknown base tag is refused.
#[cfg(feature = "net-f32")]
#[test]
fn the_correction_base_is_a_flag_of_the_asset() {
    let mut c = Content::new(29, cfg!(feature = "warping"), Some(Kind::F32));
    c.dwn = with_base(&c.dwn, CorrectionBase::ModalWarping as u8);
    let bytes = c.v1();
    let flags = u32::from_le_bytes(bytes[16..20].try_into().unwrap());
    assert_ne!(flags & format::flags::MODAL_WARPING_BASE, 0);
    let placed = Placed::new(&bytes, 0);
    let m = Model::from_bytes(placed.bytes()).unwrap();
    assert_eq!(
        m.net.as_ref().map(|n| n.net.base()),
        Some(CorrectionBase::ModalWarping)
    );
    let plain = Content::new(29, cfg!(feature = "warping"), None).v1();
    let mut claimed = plain.clone();
    let f = u32::from_le_bytes(claimed[16..20].try_into().unwrap());
    claimed[16..20].copy_from_slice(&(f | format::flags::MODAL_WARPING_BASE).to_le_bytes());
    let crc = format::model_crc(&claimed);
    claimed[format::CRC_FIELD].copy_from_slice(&crc.to_le_bytes());
    let placed = Placed::new(&claimed, 0);
    assert_eq!(
        Model::from_bytes(placed.bytes()).err(),
        Some(LoadError::BadCounts)
    );
    // A base tag the runtime does not know.
    let bad = with_base(&c.dwn, 2);
    assert_eq!(
        crate::net::required_storage(&bad).err(),
        Some(crate::net::NetError::BadHeader)
    );
}

/// The hold is a network input: it changes the correction, and an asset without the hold
/// section steps exactly like one whose hold is 0 at every node (and is smaller).
#[cfg(feature = "net-f32")]
#[test]
fn absent_hold_is_zero_hold() {
    let trajectory = |c: &Content| {
        let bytes = c.v1();
        let placed = Placed::new(&bytes, 0);
        let m = Model::from_bytes(placed.bytes()).unwrap();
        let mut words = vec![0.0f32; m.state_len()];
        let mut s = State::new(&m, &prepared(&m), &mut words).unwrap();
        let mut out = vec![0.0f32; m.output_len()];
        let mut all = Vec::new();
        for k in 0..20 {
            let g = [0.3 * (k % 4) as f32, -9.81, 0.1];
            m.step(&mut s, 1e-2, Load::uniform(g), &mut out).unwrap();
            all.extend_from_slice(&out);
        }
        (bytes.len(), all)
    };
    let mut c = Content::new(23, cfg!(feature = "warping"), Some(Kind::F32));
    let (_, held) = trajectory(&c);
    c.hold.iter_mut().for_each(|h| *h = 0.0);
    let (len_zero, zero) = trajectory(&c);
    c.hold.clear();
    let (len_absent, absent) = trajectory(&c);
    assert_ne!(held, zero, "the hold changes the correction");
    assert_eq!(zero, absent);
    assert!(len_absent < len_zero);
}

// Φ precisions: the same content with Φ stored as f32, binary16 and i16 with per-mode scales.

/// The load of step `k` of a trajectory: gravity turning every 100 steps, per-node forces on
/// some stretches, with `circular` a circular field on others.
fn load_at<'f>(k: usize, forces: &'f [f32]) -> crate::Load<'f> {
    let t = (k / 100) as f32;
    let g = [3.0 * libm::sinf(t), -9.81, 2.0 * libm::cosf(0.7 * t)];
    let base = if (k / 50) % 3 == 1 {
        crate::Load::uniform(g).with_forces(forces)
    } else {
        crate::Load::uniform(g)
    };
    #[cfg(feature = "circular")]
    if (k / 150) % 4 == 2 {
        let c = crate::Circular::new([0.2, 1.0, -0.3], [0.1, 0.0, 0.2], 6.0).unwrap();
        return base.with_circular(c);
    }
    base
}

impl Content {
    /// The file with Φ narrowed to `precision` by the public helpers.
    pub(super) fn v1_as(&self, precision: PhiPrecision) -> Vec<u8> {
        let r = self.eigenvalues.len();
        let mut halves = vec![0u16; self.mode_rows.len()];
        let mut shorts = vec![0i16; self.mode_rows.len()];
        let mut scales = vec![0.0f32; r];
        let rows = match precision {
            PhiPrecision::F32 => PhiRows::F32(&self.mode_rows),
            PhiPrecision::F16 => {
                narrow_rows_f16(&self.mode_rows, &mut halves).unwrap();
                PhiRows::F16(&halves)
            }
            PhiPrecision::I16 => {
                quantize_rows_i16(&self.mode_rows, r, &mut shorts, &mut scales).unwrap();
                PhiRows::I16 {
                    rows: &shorts,
                    scales: &scales,
                }
            }
        };
        let w = self.writer().phi_rows(rows);
        let mut out = vec![0u8; w.encoded_len().unwrap()];
        assert_eq!(w.write(&mut out).unwrap(), out.len());
        out
    }
}

/// Worst differences of one precision from f32 over a trajectory, each relative to the f32
/// trajectory's largest magnitude: of the output (u, corrected with a network) and of ũ of
/// the stored nodes (where the state keeps it; else of the output's ũ).
#[derive(Debug)]
struct PrecisionError {
    out: f32,
    linear: f32,
}

/// Steps the f32 file and the `precision` file of `content` 1000 times under the same loads.
fn precision_error(content: &Content, precision: PhiPrecision) -> PrecisionError {
    let base = Placed::new(&content.v1_as(PhiPrecision::F32), 0);
    let other = Placed::new(&content.v1_as(precision), 0);
    let m0 = Model::from_bytes(base.bytes()).unwrap();
    let m1 = Model::from_bytes(other.bytes()).unwrap();
    assert_eq!(m1.phi_precision(), precision);
    assert_eq!(m1.phi_rows().precision(), precision);
    assert_eq!(m1.mode_rows().is_empty(), precision != PhiPrecision::F32);
    let mut w0 = vec![0.0f32; m0.state_len()];
    let mut w1 = vec![0.0f32; m1.state_len()];
    assert_eq!(w0.len(), w1.len());
    let mut s0 = State::new(&m0, &prepared(&m0), &mut w0).unwrap();
    let mut s1 = State::new(&m1, &prepared(&m1), &mut w1).unwrap();
    let n = m0.stored_node_count();
    let forces: Vec<f32> = (0..3 * n).map(|i| 0.05 * libm::sinf(i as f32)).collect();
    let mut o0 = vec![0.0f32; m0.output_len()];
    let mut o1 = vec![0.0f32; m1.output_len()];
    let (mut d_out, mut d_lin, mut max_out, mut max_lin) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
    for k in 0..1000 {
        let load = load_at(k, &forces);
        m0.step(&mut s0, 1e-3, load, &mut o0).unwrap();
        m1.step(&mut s1, 1e-3, load, &mut o1).unwrap();
        for (a, b) in o0.iter().zip(&o1) {
            d_out = d_out.max((a - b).abs());
            max_out = max_out.max(a.abs());
        }
        let (l0, l1) = (s0.linear_displacements(), s1.linear_displacements());
        for (a, b) in l0.iter().zip(l1) {
            d_lin = d_lin.max((a - b).abs());
            max_lin = max_lin.max(a.abs());
        }
    }
    assert!(max_out > 0.0);
    let out = d_out / max_out;
    PrecisionError {
        out,
        linear: if max_lin > 0.0 { d_lin / max_lin } else { out },
    }
}

/// Bounds on [`precision_error`], 4× the largest figure measured over every feature set
/// (seeds 31–35, `Content::new`'s Φ uniform in ±0.4, 1000 steps, all features on): binary16
/// 2.9e-4, i16 1.55e-5 — about a quarter of binary16's relative step 2⁻¹¹ and of i16's
/// 0.4 / 32767 (errors of r = 6 entries adding at random).
const F16_BOUND: f32 = 1.2e-3;
const I16_BOUND: f32 = 6e-5;

fn check_precisions(content: &Content, label: &str) {
    for (precision, bound) in [
        (PhiPrecision::F16, F16_BOUND),
        (PhiPrecision::I16, I16_BOUND),
    ] {
        let e = precision_error(content, precision);
        std::eprintln!("{label} {precision:?}: {e:?}");
        assert!(
            e.out <= bound && e.linear <= bound,
            "{label} {precision:?}: {e:?} over {bound}"
        );
        assert!(
            e.out > 0.0,
            "{label} {precision:?}: narrowing changed nothing"
        );
    }
}

#[test]
fn precisions_step_like_f32_linear() {
    check_precisions(&Content::new(31, false, None), "linear");
}

#[cfg(feature = "warping")]
#[test]
fn precisions_step_like_f32_warped() {
    check_precisions(&Content::new(32, true, None), "warped");
}

#[cfg(feature = "net-f32")]
#[test]
fn precisions_step_like_f32_net_f32() {
    check_precisions(
        &Content::new(33, cfg!(feature = "warping"), Some(Kind::F32)),
        "net-f32",
    );
}

#[cfg(feature = "net-i16")]
#[test]
fn precisions_step_like_f32_net_i16() {
    check_precisions(
        &Content::new(34, cfg!(feature = "warping"), Some(Kind::I16)),
        "net-i16",
    );
}

#[cfg(feature = "net-i8")]
#[test]
fn precisions_step_like_f32_net_i8() {
    check_precisions(
        &Content::new(35, cfg!(feature = "warping"), Some(Kind::I8)),
        "net-i8",
    );
}

#[test]
fn narrowed_files_decode_to_the_narrowed_values() {
    let c = rich(36);
    for precision in [PhiPrecision::F32, PhiPrecision::F16, PhiPrecision::I16] {
        let placed = Placed::new(&c.v1_as(precision), 0);
        let model = Model::from_bytes(placed.bytes()).unwrap();
        let phi = model.phi_rows();
        assert_eq!(phi.len(), c.mode_rows.len());
        let r = model.mode_count();
        for (i, &x) in c.mode_rows.iter().enumerate() {
            let got = phi.get(i).unwrap();
            let tol = match precision {
                PhiPrecision::F32 => 0.0,
                PhiPrecision::F16 => x.abs() * 2f32.powi(-11),
                // Half a step of the mode's scale, 0.4 / 32767 at most.
                _ => 0.5 * 0.4 / 32767.0 * (1.0 + 1e-3),
            };
            assert!(
                (got - x).abs() <= tol,
                "{precision:?} {i} (mode {}): {got} vs {x}",
                i % r
            );
        }
        // The state's scratch holds S q and the unscaled sum: a state of any precision has
        // the f32 model's length.
        let f32_file = Placed::new(&c.v1(), 0);
        let f32_model = Model::from_bytes(f32_file.bytes()).unwrap();
        assert_eq!(model.state_len(), f32_model.state_len());
    }
}

#[test]
fn set_state_reconstructs_in_every_precision() {
    let c = Content::new(37, cfg!(feature = "warping"), None);
    let q: Vec<f32> = (0..c.eigenvalues.len())
        .map(|j| 0.1 * (j as f32 - 2.0))
        .collect();
    let zeros = vec![0.0f32; q.len()];
    let mut want: Option<Vec<f32>> = None;
    for precision in [PhiPrecision::F32, PhiPrecision::F16, PhiPrecision::I16] {
        let placed = Placed::new(&c.v1_as(precision), 0);
        let model = Model::from_bytes(placed.bytes()).unwrap();
        let mut words = vec![0.0f32; model.state_len()];
        let mut state = State::new(&model, &prepared(&model), &mut words).unwrap();
        state.set_state(&model, &q, &zeros, &zeros).unwrap();
        let u = state.linear_displacements().to_vec();
        match &want {
            None => want = Some(u),
            Some(w) => {
                let scale = w.iter().fold(0.0f32, |m, x| m.max(x.abs()));
                for (a, b) in w.iter().zip(&u) {
                    assert!((a - b).abs() <= 1e-3 * scale, "{precision:?}: {a} vs {b}");
                }
            }
        }
    }
}

/// The i16 file of content without metadata (so a table entry can be retagged as it).
fn i16_file(seed: u64) -> Vec<u8> {
    let mut c = rich(seed);
    c.metadata.clear();
    c.v1_as(PhiPrecision::I16)
}

fn put_entry(bytes: &mut [u8], kind: SectionKind, field: usize, v: u32) {
    let at = HEADER_LEN + SECTION_ENTRY_LEN * entry(bytes, kind) + 4 * field;
    put_word(bytes, at, v);
}

#[test]
fn precision_layout_errors() {
    use super::Section;
    let c = rich(38);
    let f16 = c.v1_as(PhiPrecision::F16);
    let i16 = i16_file(38);
    assert_eq!(load(&f16), Ok(()));
    assert_eq!(load(&i16), Ok(()));
    // Rows whose element type is not the precision's.
    let mut b = f16.clone();
    put_entry(&mut b, SectionKind::ModeRows, 1, Element::I16 as u32);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
    let mut b = i16.clone();
    put_entry(&mut b, SectionKind::ModeRows, 1, Element::F16 as u32);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
    let mut b = f16.clone();
    b[36] = PhiPrecision::I16 as u8;
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
    // binary16 rows in an f32 file: the wrong type (and half the bytes).
    let mut b = f16.clone();
    b[36] = PhiPrecision::F32 as u8;
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
    // i16 without its scales: the scales' entry retagged as metadata.
    let mut b = i16.clone();
    put_entry(&mut b, SectionKind::ModeScales, 1, Element::Bytes as u32);
    put_entry(
        &mut b,
        SectionKind::ModeScales,
        0,
        SectionKind::Metadata as u32,
    );
    recrc(&mut b);
    assert_eq!(
        load(&b).unwrap_err(),
        LoadError::MissingSection(SectionKind::ModeScales)
    );
    // Scales in a file whose rows are binary16.
    let mut b = i16.clone();
    b[36] = PhiPrecision::F16 as u8;
    put_entry(&mut b, SectionKind::ModeRows, 1, Element::F16 as u32);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
    // Scales of the wrong length (a count that disagrees with r).
    let mut b = i16.clone();
    put_entry(&mut b, SectionKind::ModeScales, 2, 5);
    recrc(&mut b);
    assert!(load(&b).is_err());
    let _ = Section::ModeScales;
}

#[test]
fn precision_value_errors() {
    use super::Section;
    let i16 = i16_file(39);
    for (x, want) in [
        (f32::NAN, LoadError::NonFinite(Section::ModeScales)),
        (f32::INFINITY, LoadError::NonFinite(Section::ModeScales)),
        (0.0, LoadError::Negative(Section::ModeScales)),
        (-0.0, LoadError::Negative(Section::ModeScales)),
        (-1e-3, LoadError::Negative(Section::ModeScales)),
        // Finite, but 32767 s r overflows f32: the row bound is not finite.
        (1e38, LoadError::NonFinite(Section::ModeRows)),
    ] {
        let mut b = i16.clone();
        write_reals(&mut b, SectionKind::ModeScales, 1, x);
        assert_eq!(load(&b).unwrap_err(), want, "scale {x}");
    }
    // A zero mode column is written as zeros with scale 1 and loads.
    let mut c = Content::new(40, false, None);
    let r = c.eigenvalues.len();
    for row in c.mode_rows.chunks_exact_mut(r) {
        row[2] = 0.0;
    }
    let placed = Placed::new(&c.v1_as(PhiPrecision::I16), 0);
    let model = Model::from_bytes(placed.bytes()).unwrap();
    let PhiRows::I16 { rows, scales } = model.phi_rows() else {
        panic!("not i16");
    };
    assert_eq!(scales[2], 1.0);
    assert!(rows.chunks_exact(r).all(|row| row[2] == 0));

    // binary16 infinities and NaNs.
    let f16 = rich(41).v1_as(PhiPrecision::F16);
    let at = section_offset(&f16, SectionKind::ModeRows) + 2 * 7;
    for bits in [0x7C00u16, 0xFC00, 0x7E00, 0x7C01, 0xFFFF] {
        let mut b = f16.clone();
        b[at..at + 2].copy_from_slice(&bits.to_le_bytes());
        recrc(&mut b);
        assert_eq!(
            load(&b).unwrap_err(),
            LoadError::NonFinite(Section::ModeRows),
            "{bits:#06x}"
        );
    }
    // The largest finite binary16 loads.
    let mut b = f16.clone();
    b[at..at + 2].copy_from_slice(&0x7BFFu16.to_le_bytes());
    recrc(&mut b);
    assert_eq!(load(&b), Ok(()));
}

#[test]
fn writer_checks_the_rows_shape() {
    let c = Content::new(42, false, None);
    let r = c.eigenvalues.len();
    let halves = vec![0u16; c.mode_rows.len() - 1];
    let w = c.writer().phi_rows(PhiRows::F16(&halves));
    assert_eq!(
        w.encoded_len().unwrap_err(),
        WriteError::Shape(SectionKind::ModeRows)
    );
    let shorts = vec![0i16; c.mode_rows.len()];
    let scales = vec![1.0f32; r + 1];
    let w = c.writer().phi_rows(PhiRows::I16 {
        rows: &shorts,
        scales: &scales,
    });
    assert_eq!(
        w.encoded_len().unwrap_err(),
        WriteError::Shape(SectionKind::ModeScales)
    );
    // The f32 form given explicitly writes the same file as the plain writer.
    let w = c.writer().phi_rows(PhiRows::F32(&c.mode_rows));
    let mut out = vec![0u8; w.encoded_len().unwrap()];
    w.write(&mut out).unwrap();
    assert_eq!(out, c.v1());
    // binary16 halves the rows' bytes.
    let f16 = c.v1_as(PhiPrecision::F16).len();
    assert!(c.v1().len() - f16 >= 2 * c.mode_rows.len() - SECTION_ALIGN);
}

/// rich(seed), loaded.
fn with_render(seed: u64) -> (Content, Placed) {
    let c = rich(seed);
    let placed = Placed::new(&c.v1(), 0);
    (c, placed)
}

/// x̄_v + Σ_k w_vk u_k in f64, the oracle of `render_positions`.
fn render_oracle(r: &RenderContent, u: &[f32]) -> Vec<f64> {
    let mut x = Vec::new();
    for v in 0..r.rest.len() / 3 {
        for a in 0..3 {
            let mut xa = f64::from(r.rest[3 * v + a]);
            for k in 0..4 {
                let node = r.nodes[4 * v + k] as usize;
                xa += f64::from(r.weights[4 * v + k]) * f64::from(u[3 * node + a]);
            }
            x.push(xa);
        }
    }
    x
}

#[test]
fn render_positions_write_rest_plus_weighted_displacements_into_a_strided_buffer() {
    let (c, placed) = with_render(41);
    let m = Model::from_bytes(placed.bytes()).unwrap();
    let r = c.render.as_ref().unwrap();
    assert_eq!(m.render_vertex_count(), 9);
    assert_eq!(m.render_triangles(), &r.triangles[..]);
    let mesh = m.render_mesh().unwrap();
    assert_eq!((mesh.vertex_count(), mesh.triangle_count()), (9, 5));
    let mut rng = Rng(7);
    let u: Vec<f32> = (0..m.output_len()).map(|_| rng.range(-2.0, 2.0)).collect();
    let want = render_oracle(r, &u);
    for stride in [3usize, 5, 8] {
        let len = m.render_buffer_len(stride).unwrap();
        assert_eq!(len, 8 * stride + 3);
        // One spare float past the end: a longer buffer is fine and stays untouched there.
        let mut buf = vec![-7.5f32; len + 1];
        m.render_positions(&u, &mut buf, stride).unwrap();
        for (i, x) in buf.iter().enumerate() {
            let (v, a) = (i / stride, i % stride);
            if a < 3 && v < 9 {
                let w = want[3 * v + a];
                assert!(
                    (f64::from(*x) - w).abs() <= 1e-5 * (1.0 + w.abs()),
                    "{x} vs {w}"
                );
            } else {
                assert_eq!(*x, -7.5, "stride {stride}: float {i} was written");
            }
        }
    }
    // A zero displacement gives the rest positions exactly.
    let mut buf = vec![0.0f32; 27];
    m.render_positions(&vec![0.0; m.output_len()], &mut buf, 3)
        .unwrap();
    assert_eq!(buf, r.rest);
}

#[test]
fn render_calls_with_bad_input_write_nothing() {
    let (_, placed) = with_render(42);
    let m = Model::from_bytes(placed.bytes()).unwrap();
    let u = vec![0.25f32; m.output_len()];
    let need = m.render_buffer_len(4).unwrap();
    let mut nan = u.clone();
    nan[7] = f32::NAN;
    let huge = vec![3e38f32; u.len()];
    let cases: [(&[f32], usize, usize, StepError); 7] = [
        (&u, 4, need - 1, StepError::PositionsLength),
        (&u, 2, 3 * 9, StepError::Stride),
        (&u, 0, need, StepError::Stride),
        (&u[1..], 4, need, StepError::OutputLength),
        (&[], 4, need, StepError::OutputLength),
        (&nan, 4, need, StepError::NonFiniteLoad),
        (&huge, 4, need, StepError::Overflow),
    ];
    for (disp, stride, len, want) in cases {
        let mut buf = vec![9.0f32; len];
        assert_eq!(m.render_positions(disp, &mut buf, stride), Err(want));
        assert!(
            buf.iter().all(|&x| x == 9.0),
            "{want:?} wrote into the buffer"
        );
    }
    // Normals: short buffers, a bad stride and a NaN position are refused before writing.
    let pos = vec![0.5f32; 27];
    for (p, ps, ns, nlen, want) in [
        (&pos[..26], 3, 3, 27, StepError::PositionsLength),
        (&pos[..], 3, 3, 26, StepError::PositionsLength),
        (&pos[..], 3, 2, 27, StepError::Stride),
    ] {
        let mut n = vec![9.0f32; nlen];
        assert_eq!(m.render_normals(p, ps, &mut n, ns), Err(want));
        assert!(n.iter().all(|&x| x == 9.0));
    }
    let mut nan = pos.clone();
    nan[4] = f32::NAN;
    let mut n = vec![9.0f32; 27];
    assert_eq!(
        m.render_normals(&nan, 3, &mut n, 3),
        Err(StepError::NonFiniteLoad)
    );
    assert!(n.iter().all(|&x| x == 9.0));
    // A model without a render mesh: count 0, no triangles, every call refused.
    let plain = Content::new(43, false, None).v1();
    let placed = Placed::new(&plain, 0);
    let m = Model::from_bytes(placed.bytes()).unwrap();
    assert_eq!(
        (m.render_vertex_count(), m.render_triangles().len()),
        (0, 0)
    );
    assert!(m.render_mesh().is_none());
    let mut buf = vec![9.0f32; 30];
    assert_eq!(
        m.render_positions(&vec![0.0; m.output_len()], &mut buf, 3),
        Err(StepError::NoRenderMesh)
    );
    assert_eq!(
        m.render_normals(&pos, 3, &mut buf, 3),
        Err(StepError::NoRenderMesh)
    );
}

#[test]
fn render_normals_are_unit_area_weighted_and_leave_other_floats() {
    // Two triangles of a unit square in z = 0 (normal +z) and one tilted triangle sharing
    // vertex 0: its normal mixes in by area.
    let mut c = Content::new(44, false, None);
    let o = c.output.len() as u32;
    let rest = vec![
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 2.0,
    ];
    c.render = Some(RenderContent {
        weights: [1.0, 0.0, 0.0, 0.0].repeat(5),
        nodes: (0..20).map(|k| k % o).collect(),
        rest,
        triangles: vec![0, 1, 2, 0, 2, 3, 0, 3, 4],
    });
    let placed = Placed::new(&c.v1(), 0);
    let m = Model::from_bytes(placed.bytes()).unwrap();
    let mut pos = vec![0.0f32; m.render_buffer_len(3).unwrap()];
    m.render_positions(&vec![0.0; m.output_len()], &mut pos, 3)
        .unwrap();
    let mut n = vec![5.0f32; m.render_buffer_len(6).unwrap() + 3];
    m.render_normals(&pos, 3, &mut n, 6).unwrap();
    let normal = |v: usize| [n[6 * v], n[6 * v + 1], n[6 * v + 2]];
    // Vertices 1 and 2 see only the square's +z triangles.
    assert_eq!(normal(1), [0.0, 0.0, 1.0]);
    assert_eq!(normal(2), [0.0, 0.0, 1.0]);
    // Vertex 4 sees only the triangle (0, 3, 4) in the plane x = 0: (0,1,0) × (0,0,2) = +2x.
    assert_eq!(normal(4), [1.0, 0.0, 0.0]);
    // Vertex 0: (0,0,1) + (0,0,1) from the square's triangles (twice their area each) and
    // (2,0,0) from the tilted one: (2, 0, 2) / |…|.
    let h = core::f32::consts::FRAC_1_SQRT_2;
    let n0 = normal(0);
    assert!((n0[0] - h).abs() < 1e-6 && n0[1] == 0.0 && (n0[2] - h).abs() < 1e-6);
    // The floats between normals are untouched.
    for v in 0..5 {
        assert_eq!(&n[6 * v + 3..6 * v + 6], &[5.0; 3]);
    }
}

#[test]
fn render_value_errors() {
    let c = rich(45);
    let bytes = c.v1();
    let o = c.output.len() as u32;
    let cases: [(SectionKind, usize, f32, LoadError); 6] = [
        (
            SectionKind::RenderWeights,
            5,
            f32::NAN,
            LoadError::NonFinite(crate::Section::RenderWeights),
        ),
        (SectionKind::RenderWeights, 4, 0.75, LoadError::WeightSum),
        (
            SectionKind::RenderVertices,
            2,
            f32::INFINITY,
            LoadError::NonFinite(crate::Section::RenderPositions),
        ),
        (
            SectionKind::RenderVertices,
            2,
            3e38,
            LoadError::NonFinite(crate::Section::RenderPositions),
        ),
        (
            SectionKind::RenderNodes,
            7,
            f32::from_bits(o),
            LoadError::IndexOutOfRange(crate::Section::RenderNodes),
        ),
        (
            SectionKind::RenderTriangles,
            3,
            f32::from_bits(9),
            LoadError::IndexOutOfRange(crate::Section::RenderTriangles),
        ),
    ];
    for (kind, index, x, want) in cases {
        let mut b = bytes.clone();
        write_reals(&mut b, kind, index, x);
        assert_eq!(load(&b).unwrap_err(), want, "{kind}");
    }
    // The largest index in range is accepted.
    let mut b = bytes.clone();
    write_reals(&mut b, SectionKind::RenderTriangles, 3, f32::from_bits(8));
    assert_eq!(load(&b), Ok(()));
}

#[test]
fn render_layout_errors() {
    let mut c = rich(46);
    c.metadata.clear();
    let bytes = c.v1();
    assert_eq!(load(&bytes), Ok(()));
    // Each render section retagged as metadata: the group is incomplete.
    for kind in [
        SectionKind::RenderWeights,
        SectionKind::RenderVertices,
        SectionKind::RenderTriangles,
        SectionKind::RenderNodes,
    ] {
        let mut b = bytes.clone();
        put_entry(&mut b, kind, 0, SectionKind::Metadata as u32);
        put_entry(&mut b, SectionKind::Metadata, 1, Element::Bytes as u32);
        recrc(&mut b);
        assert_eq!(load(&b).unwrap_err(), LoadError::MissingSection(kind));
    }
    // The last section (the weight nodes) one vertex short: its length disagrees with V.
    let mut b = bytes.clone();
    let last = entry(&b, SectionKind::RenderNodes);
    let at = HEADER_LEN + SECTION_ENTRY_LEN * last + 12;
    let len = get_word(&b, at);
    put_word(&mut b, at, len - 16);
    b.truncate(b.len() - 16);
    let file_len = b.len() as u32;
    put_word(&mut b, 8, file_len);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadCounts);
    // The render sections in the wrong element type.
    let mut b = bytes.clone();
    put_entry(&mut b, SectionKind::RenderNodes, 1, Element::F32 as u32);
    recrc(&mut b);
    assert_eq!(load(&b).unwrap_err(), LoadError::BadSectionTable);
}

#[test]
fn writer_refuses_inconsistent_render_sections() {
    let mut c = rich(47);
    c.render.as_mut().unwrap().nodes.pop();
    assert_eq!(
        c.writer().encoded_len(),
        Err(WriteError::Shape(SectionKind::RenderNodes))
    );
    let mut c = rich(47);
    c.render.as_mut().unwrap().triangles.pop();
    assert_eq!(
        c.writer().encoded_len(),
        Err(WriteError::Shape(SectionKind::RenderTriangles))
    );
    let mut c = rich(47);
    c.render.as_mut().unwrap().rest.pop();
    assert_eq!(
        c.writer().encoded_len(),
        Err(WriteError::Shape(SectionKind::RenderVertices))
    );
}

/// A prepared model for `model` whose words live for the rest of the test run (leaked: test
/// code only), so a test can make states without keeping the words in scope.
pub(super) fn prepared(model: &Model<'_>) -> Prepared<'static> {
    let words = Box::leak(vec![0.0f32; model.prepared_len()].into_boxed_slice());
    Prepared::new(model, words).unwrap()
}

/// A version-2 file (the per-mode dynamics in separate sections) still loads, and steps
/// exactly as the version-3 file of the same content, with and without every correction.
#[test]
fn a_version_2_file_loads_and_steps_as_version_3() {
    let mut c = rich(31);
    let r = c.eigenvalues.len();
    let coefficients: Vec<f32> = (0..3 * r).map(|k| 0.05 + 0.01 * k as f32).collect();
    for with_corrections in [false, true] {
        let writer = c.writer();
        let writer = if with_corrections {
            writer
                .deformation_damping(&coefficients)
                .period_correction(&coefficients)
                .whirl_correction(&coefficients)
        } else {
            writer
        };
        let encode = |w: AssetWriter<'_>| {
            let mut out = vec![0u8; w.encoded_len().unwrap()];
            w.write(&mut out).unwrap();
            out
        };
        let (v3, v2) = (encode(writer), encode(writer.version_2()));
        assert_eq!(u16::from_le_bytes([v2[4], v2[5]]), MODEL_FORMAT_V2);
        assert_eq!(u16::from_le_bytes([v3[4], v3[5]]), MODEL_FORMAT_VERSION);
        let (p2, p3) = (Placed::new(&v2, 0), Placed::new(&v3, 0));
        let (m2, m3) = (
            Model::from_bytes(p2.bytes()).unwrap(),
            Model::from_bytes(p3.bytes()).unwrap(),
        );
        assert_eq!(m2.deformation_damping(), m3.deformation_damping());
        assert_eq!(
            m2.whirl_correction().len(),
            if with_corrections { 3 * r } else { 0 }
        );
        let (mut w2, mut w3) = (vec![0.0; m2.state_len()], vec![0.0; m3.state_len()]);
        let mut s2 = State::new(&m2, &prepared(&m2), &mut w2).unwrap();
        let mut s3 = State::new(&m3, &prepared(&m3), &mut w3).unwrap();
        let (mut o2, mut o3) = (vec![0.0; m2.output_len()], vec![0.0; m3.output_len()]);
        for k in 0..40 {
            let g = Load::uniform([0.3 * (k % 4) as f32, -9.81, 0.0]);
            m2.step(&mut s2, 0.01, g, &mut o2).unwrap();
            m3.step(&mut s3, 0.01, g, &mut o3).unwrap();
            assert_eq!(o2, o3);
        }
    }
    // The law's flags belong to version 3: a version-2 header carrying one is refused.
    c.render = None;
    let mut v2 = vec![0u8; c.writer().version_2().encoded_len().unwrap()];
    c.writer().version_2().write(&mut v2).unwrap();
    let flags = get_word(&v2, 16) | flags::PERIOD_CORRECTION;
    put_word(&mut v2, 16, flags);
    recrc(&mut v2);
    assert_eq!(
        load(&v2).unwrap_err(),
        LoadError::UnsupportedFlags(flags::PERIOD_CORRECTION)
    );
}
