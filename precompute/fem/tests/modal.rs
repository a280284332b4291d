//! Integration tests of `modal`: cantilever natural frequencies against Euler–Bernoulli beam
//! theory, and (ignored, release only) the eigensolve timing on the paper's dragon.

use deepwarp_fem::fem::{Model, SparseCholesky};
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh::{self, generate};
use deepwarp_fem::modal::{self, ModalOptions, Modes};
use std::f64::consts::PI;
use std::path::Path;
use std::time::Instant;

/// β_n L of a clamped-free Euler–Bernoulli beam (roots of 1 + cos βL cosh βL = 0).
const BETA_L: [f64; 3] = [1.875_104_07, 4.694_091_13, 7.854_757_44];

/// Static tip compliance of the clamped beam under a total tip load P along the unit
/// transverse direction `dir` (spread equally over the tip-face nodes): δ = mean tip
/// displacement along `dir`, and the effective bending stiffness EI_h = P L³ / (3δ).
fn effective_ei(model: &Model, length: f64, dir: [f64; 3]) -> f64 {
    let nodes = model.mesh().nodes();
    let tip: Vec<usize> = (0..nodes.len())
        .filter(|&i| (nodes[i][0] - length).abs() < 1e-12)
        .collect();
    let p = 1.0;
    let mut f = vec![0.0; model.free_dof_count()];
    for &i in &tip {
        for (m, &dm) in dir.iter().enumerate() {
            if let Some(k) = model.free_index(3 * i + m) {
                f[k] = p / tip.len() as f64 * dm;
            }
        }
    }
    let mut chol = SparseCholesky::new(model).unwrap();
    chol.factorize(model, model.rest_stiffness().val()).unwrap();
    chol.solve_in_place(&mut f);
    let mut full = vec![0.0; model.dof_count()];
    model.extend(&f, &mut full);
    let delta: f64 = tip
        .iter()
        .map(|&i| (0..3).map(|m| full[3 * i + m] * dir[m]).sum::<f64>())
        .sum::<f64>()
        / tip.len() as f64;
    p * length.powi(3) / (3.0 * delta)
}

/// For mode j: the fraction of its kinetic energy (M-weighted |φ|²) carried by the rigid
/// transverse translation of each cross-section (mean (u_y, u_z) over the nodes at one x),
/// and the unit direction of that translation where it is largest. Bending modes translate
/// sections (fraction near 1); torsion and axial modes do not (fraction near 0).
fn section_translation(model: &Model, modes: &Modes, j: usize) -> (f64, [f64; 2]) {
    let nodes = model.mesh().nodes();
    let u = modes.expand(j);
    let m = model.lumped_mass();
    let mut layers: std::collections::BTreeMap<i64, (f64, [f64; 2])> = Default::default();
    let mut total = 0.0;
    for (i, p) in nodes.iter().enumerate() {
        let key = (p[0] * 1e6).round() as i64;
        let e = layers.entry(key).or_insert((0.0, [0.0; 2]));
        e.0 += m[i];
        e.1[0] += m[i] * u[3 * i + 1];
        e.1[1] += m[i] * u[3 * i + 2];
        total += m[i] * (u[3 * i].powi(2) + u[3 * i + 1].powi(2) + u[3 * i + 2].powi(2));
    }
    let mut trans = 0.0;
    let mut best = (0.0, [0.0; 2]);
    for (mass, s) in layers.values() {
        let mean = [s[0] / mass, s[1] / mass];
        let e = mass * (mean[0].powi(2) + mean[1].powi(2));
        trans += e;
        if e > best.0 {
            let norm = e.sqrt() / mass.sqrt();
            best = (e, [mean[0] / norm, mean[1] / norm]);
        }
    }
    (trans / total, best.1)
}

/// Cantilever natural frequencies against Euler–Bernoulli theory,
/// f_n = (β_n L)² / (2π L²) · √(EI / (ρA)).
///
/// Beam 20 × 1 × 1 (L/h = 20), 80 × 4 × 4 hex cells split into six Kuhn tets each (2025
/// nodes), clamped at x = 0, linear material E = 10⁶, ν = 0.3, ρ = 1; the 24 lowest modes.
///
/// The discrete beam is much stiffer than the continuum: linear tets cannot bend without
/// spurious shear strain, and with 4 cells across the section they lock. The raw comparison
/// with EI = E h⁴/12 is off by +5 % to +17 %. Calibration: the discrete beam's own bending
/// stiffness EI_h is measured from its static linear tip compliance, EI_h = P L³ / (3δ) (tip
/// load spread over the tip face, δ its mean deflection; at L/h = 20 the tip shear compliance
/// is ≈ 0.2 % of δ), and the frequencies predicted with EI_h are compared. What is left
/// grows with n as the physics Euler–Bernoulli omits (shear and rotary inertia) predicts:
/// the first-order Timoshenko factor 1 − ½(β_n r)²(1 + E/κG), r² = h²/12, κ = 5/6, is
/// −0.15 %, −0.95 %, −2.6 % for n = 1, 2, 3, and with it every mode agrees to ≈ 1 %.
///
/// The section is square, so bending comes in nearly degenerate pairs, but not along y and
/// z: the mesh is exactly symmetric under swapping y ↔ z (Kuhn's six tets all share the cell
/// diagonal (1, 1, 1), which that swap fixes) but not under y → −y (every y–z face is cut
/// along the same diagonal (0, 1, 1)). So the modes bend along the two section diagonals
/// (0, 1, ±1)/√2 (asserted: > 0.99 of the section translation along one of them), and the
/// locking differs between them — bending along the cut diagonals is stiffer. The pair split
/// is large at this resolution, ≈ 7 %, and equals √(EI_h+ / EI_h−) from the static
/// compliances to < 0.5 % (asserted < 1 %).
///
/// The measured frequencies and errors, with the command that prints them, are in
/// `docs/modal.md`.
#[test]
fn cantilever_frequencies_match_euler_bernoulli() {
    let (l, h, young, rho) = (20.0, 1.0, 1e6, 1.0);
    let mesh = generate::beam([l, h, h], [80, 4, 4]);
    let fixed: Vec<bool> = mesh.nodes().iter().flat_map(|p| [p[0] == 0.0; 3]).collect();
    let mat = material::make(MaterialKind::Linear, young, 0.3).unwrap();
    let model = Model::new(mesh, mat, rho, fixed).unwrap();
    let opts = ModalOptions::default();
    let modes = modal::compute(&model, 24, &opts).unwrap();
    assert!(modes.max_residual() < 1e-8);
    let f = modes.frequencies_hz();

    let s = std::f64::consts::FRAC_1_SQRT_2;
    let dirs = [[0.0, s, s], [0.0, s, -s]];
    let ei_exact = young * h.powi(4) / 12.0;
    let area = h * h;
    let eb =
        |ei: f64, n: usize| BETA_L[n].powi(2) / (2.0 * PI * l * l) * (ei / (rho * area)).sqrt();

    // Classify: bending modes translate sections; sort them by direction.
    let mut bending: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for (j, &fj) in f.iter().enumerate() {
        let (frac, d) = section_translation(&model, &modes, j);
        if frac > 0.5 {
            let along = |k: usize| (d[0] * dirs[k][1] + d[1] * dirs[k][2]).abs();
            let k = if along(0) >= along(1) { 0 } else { 1 };
            assert!(
                along(k) > 0.99,
                "mode {j} bends along ({:.3}, {:.3})",
                d[0],
                d[1]
            );
            bending[k].push(fj);
        }
    }
    // First-order Timoshenko correction (shear + rotary inertia) of mode n:
    // f_T / f_EB ≈ 1 − ½ (β_n r)² (1 + E / (κG)), r² = I/A = h²/12, κ = 5/6.
    let shear = 1.0 + 2.0 * (1.0 + 0.3) / (5.0 / 6.0);
    let timoshenko = |n: usize| 1.0 - 0.5 * (BETA_L[n] / l).powi(2) * (h * h / 12.0) * shear;
    let mut ei_h = [0.0; 2];
    for (k, dir) in dirs.iter().enumerate() {
        ei_h[k] = effective_ei(&model, l, *dir);
        eprintln!(
            "direction (0, {:.3}, {:.3}): EI_h / EI = {:.4}",
            dir[1],
            dir[2],
            ei_h[k] / ei_exact
        );
        assert!(bending[k].len() >= 3, "found {:?}", bending[k]);
        for n in 0..3 {
            let (raw, cal) = (eb(ei_exact, n), eb(ei_h[k], n));
            let got = bending[k][n];
            let err_cal = got / cal - 1.0;
            let err_tim = got / (cal * timoshenko(n)) - 1.0;
            eprintln!(
                "  n = {}: f = {got:.5} Hz, EB(EI) {raw:.5} ({:+.2} %), EB(EI_h) {cal:.5} \
                 ({:+.2} %), with Timoshenko {:+.2} %",
                n + 1,
                100.0 * (got / raw - 1.0),
                100.0 * err_cal,
                100.0 * err_tim
            );
            // The raw continuum prediction is far off (locking), the calibrated one close,
            // and what is left is the shear / rotary-inertia physics Euler–Bernoulli omits.
            assert!(got > raw * 1.04, "n = {n}: locking should stiffen the beam");
            assert!(
                err_cal.abs() < [0.005, 0.025, 0.05][n],
                "n = {n}: {err_cal}"
            );
            assert!(err_tim.abs() < 0.015, "n = {n}: {err_tim}");
        }
    }
    // The pair splits by exactly the static anisotropy of the two diagonal directions.
    let ratio = (ei_h[0] / ei_h[1]).sqrt();
    for (n, (&a, &b)) in bending[0].iter().zip(&bending[1]).take(3).enumerate() {
        eprintln!(
            "  pair {}: f+ / f- = {:.4} (split {:.2} %), sqrt(EI_h+ / EI_h-) = {ratio:.4}",
            n + 1,
            a / b,
            200.0 * (a - b).abs() / (a + b)
        );
        assert!(
            (a / b - ratio).abs() < 0.01,
            "pair {n}: {} vs {ratio}",
            a / b
        );
    }
}

/// Read a `.fixed.txt` anchor file: first line the count, then one 0-based DOF per line.
fn read_fixed(path: &Path, dofs: usize) -> Vec<bool> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut it = text.split_whitespace().map(|t| t.parse::<usize>().unwrap());
    let count = it.next().unwrap();
    let mut fixed = vec![false; dofs];
    let mut seen = 0;
    for d in it {
        fixed[d] = true;
        seen += 1;
    }
    assert_eq!(seen, count);
    fixed
}

/// Eigensolve timing on the paper's dragon (13 749 nodes, 51 850 tets); release only:
/// `cargo test --release -p deepwarp-fem --test modal -- --ignored --nocapture` (results in
/// `docs/benchmarks.md`, the command in `docs/modal.md`).
#[test]
#[ignore = "multi-second timing on the paper's dragon; run in release with --ignored"]
fn dragon_eigensolve_timing() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/meshes/paper");
    let t = Instant::now();
    let mesh = mesh::read(&dir.join("dragon.1.node")).unwrap();
    let fixed = read_fixed(&dir.join("dragon.1.fixed.txt"), 3 * mesh.node_count());
    let mat = material::make(MaterialKind::Linear, 30.0, 0.2).unwrap();
    let (nodes, tets) = (mesh.node_count(), mesh.tet_count());
    let model = Model::new(mesh, mat, 1.0, fixed).unwrap();
    eprintln!(
        "dragon: {nodes} nodes, {tets} tets, {} free DOFs, model {:.2} s",
        model.free_dof_count(),
        t.elapsed().as_secs_f64()
    );
    let counts: Vec<usize> = std::env::var("MODAL_COUNTS")
        .ok()
        .map(|s| s.split(',').map(|c| c.parse().unwrap()).collect())
        .unwrap_or_else(|| vec![10, 40, 100]);
    for r in counts {
        let t = Instant::now();
        let modes = modal::compute(&model, r, &ModalOptions::default()).unwrap();
        let secs = t.elapsed().as_secs_f64();
        let f = modes.frequencies_hz();
        eprintln!(
            "r = {r}: {secs:.2} s, max residual {:.2e}, orthonormality {:.2e}, attempts {}, \
             max_dim {}, {} solves, Sturm {:?}, f1 {:.5} Hz, f_r {:.5} Hz; factor {:.2} s, \
             solves {:.2} s, Sturm {:.2} s",
            modes.max_residual(),
            modes.orthonormality_error(),
            modes.info.attempts,
            modes.info.max_dim,
            modes.info.operator_applications,
            modes.info.sturm,
            f[0],
            f[r - 1],
            modes.info.factor_seconds,
            modes.info.solve_seconds,
            modes.info.sturm_seconds
        );
        assert!(modes.max_residual() <= 1e-8);
    }
}
