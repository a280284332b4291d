//! The nonlinear truth's steady whirl under a uniform field turning about x with period P:
//! in the frame turning with the field, the field is constant and every node feels the
//! centrifugal load Ω² m_i P u_i (P the projection off the axis; a whirl moves each node on a
//! circle of its own lateral displacement). Found by the fixed point u ← solve_static(f +
//! Ω² M P u), which converges below the whirl's resonance. Prints P, the probe's (x ≥ 5.999)
//! mean lateral displacement and the iterations.
//!
//! ```text
//! cargo run --release -p deepwarp-eval --example steady_whirl -- \
//!     MESH YOUNG POISSON DENSITY MATERIAL FIX G P...
//! ```

use deepwarp_eval::body::Body;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::solver::{NewtonOptions, solve_static};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 8 {
        return Err("usage: MESH YOUNG POISSON DENSITY MATERIAL FIX G P...".into());
    }
    let body = Body {
        mesh: PathBuf::from(&a[0]),
        young: a[1].parse()?,
        poisson: a[2].parse()?,
        density: a[3].parse()?,
        fix: vec![a[5].clone()],
        fix_file: None,
    };
    let kind: MaterialKind = a[4].parse()?;
    let g: f64 = a[6].parse()?;
    let truth = body.build(kind, true)?;
    let masses = truth.lumped_mass().to_vec();
    let nodes = truth.mesh().nodes().to_vec();
    let probe: Vec<usize> = (0..nodes.len()).filter(|&i| nodes[i][0] >= 5.999).collect();
    let f: Vec<f64> = masses.iter().flat_map(|m| [0.0, -m * g, 0.0]).collect();
    let opts = NewtonOptions {
        load_steps: 8,
        ..NewtonOptions::default()
    };
    let start = solve_static(&truth, &f, &opts, None);
    for p in &a[7..] {
        let period: f64 = p.parse()?;
        let w2 = (std::f64::consts::TAU / period).powi(2);
        let mut u = start.u.clone();
        let mut done = None;
        for it in 1..=200 {
            let load: Vec<f64> = f
                .iter()
                .enumerate()
                .map(|(d, fd)| {
                    if d % 3 == 0 {
                        *fd
                    } else {
                        fd + w2 * masses[d / 3] * u[d]
                    }
                })
                .collect();
            let next = solve_static(&truth, &load, &NewtonOptions::default(), Some(&u));
            if !next.converged {
                break;
            }
            let change = next
                .u
                .iter()
                .zip(&u)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let size = next.u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            u = next.u;
            if change <= 1e-6 * size {
                done = Some(it);
                break;
            }
            if size > 100.0 {
                break;
            }
        }
        let lateral = probe
            .iter()
            .map(|&i| (u[3 * i + 1].powi(2) + u[3 * i + 2].powi(2)).sqrt())
            .sum::<f64>()
            / probe.len() as f64;
        match done {
            Some(it) => println!("P {period} s: probe lateral {lateral:.3} m ({it} iterations)"),
            None => println!("P {period} s: no steady whirl found (last {lateral:.3} m)"),
        }
    }
    Ok(())
}
