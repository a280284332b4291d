//! Prints, for a body's lowest linear modes, the stiffness of the nonlinear truth and of
//! stiffness warping about their static equilibria under each mode's load
//! (`deepwarp_eval::damping::tangent_stiffness`), and what their ratio makes of the swing's
//! frequency. With `cross` after MODES, also each mode's stiffness about the equilibria under
//! every other mode's load (`damping::cross_stiffness`); with `whirl AX,AY,AZ`, a whirl about
//! that axis at each mode's equilibria (`damping::whirl`: the whirl mass and the share of the
//! centrifugal load that rotating it back keeps); with `damping`, each mode's
//! λ_eff / λ (`damping::mode_ratios`, the deformation damping's measurement) next to the same
//! ratio for motion along every other mode about its equilibria (`damping::cross_ratios`).
//!
//! ```text
//! cargo run --release -p deepwarp-eval --example tangent_stiffness -- \
//!     MESH YOUNG POISSON DENSITY MATERIAL FIX [MODES [cross | damping | whirl AX,AY,AZ]]
//! ```

use deepwarp_eval::body::Body;
use deepwarp_eval::damping::{
    RANGE_IN_RADII, cross_ratios, cross_stiffness, mode_ratios, tangent_stiffness, whirl,
};
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::modal::{self, ModalOptions};
use deepwarp_learn::asset::ModelModes;
use deepwarp_learn::features::StaticNodeData;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 6 {
        return Err(
            "usage: MESH YOUNG POISSON DENSITY MATERIAL FIX [MODES [cross | damping | whirl AX,AY,AZ]]"
                .into(),
        );
    }
    let body = Body {
        mesh: PathBuf::from(&a[0]),
        young: a[1].parse()?,
        poisson: a[2].parse()?,
        density: a[3].parse()?,
        fix: vec![a[5].clone()],
        fix_file: None,
    };
    let count: usize = a.get(6).map_or(Ok(1), |s| s.parse())?;
    let kind: MaterialKind = a[4].parse()?;
    let (lin, truth) = (
        body.build(MaterialKind::Linear, true)?,
        body.build(kind, true)?,
    );
    let modes = modal::compute(&lin, count, &ModalOptions::default())?;
    let all = ModelModes::new(&lin, &modes);
    let data = StaticNodeData::from_fixed_dofs(lin.mesh(), lin.fixed_dofs())?;
    let range = RANGE_IN_RADII * data.sphere_radius;
    println!("mode | ρ | truth | warping | ω warping / ω truth");
    for (j, &lambda) in all.eigenvalues.iter().enumerate() {
        let phi = all.mode(j);
        for (rho, t, w) in tangent_stiffness(&truth, &lin, &data, &phi, lambda, range) {
            println!(
                "{} | {rho} | {t:.4} | {w:.4} | {:.4}",
                j + 1,
                (w / t).sqrt()
            );
        }
    }
    if a.get(7).map(String::as_str) == Some("cross") {
        println!("load mode | probe mode | ρ | truth | warping | ω warping / ω truth");
        for j in 0..count {
            for k in (0..count).filter(|&k| k != j) {
                let (pj, pk) = (all.mode(j), all.mode(k));
                let (lj, lk) = (all.eigenvalues[j], all.eigenvalues[k]);
                for (rho, t, w) in cross_stiffness(&truth, &lin, &data, (&pj, lj), (&pk, lk), range)
                {
                    println!(
                        "{} | {} | {rho} | {t:.4} | {w:.4} | {:.4}",
                        j + 1,
                        k + 1,
                        (w / t).sqrt()
                    );
                }
            }
        }
    }
    if a.get(7).map(String::as_str) == Some("damping") {
        println!("load mode | motion mode | ρ | λ_eff / λ");
        for j in 0..count {
            let (pj, lj) = (all.mode(j), all.eigenvalues[j]);
            for k in 0..count {
                let ratios = if k == j {
                    mode_ratios(&truth, &lin, &pj, lj, range).ratios
                } else {
                    let (pk, lk) = (all.mode(k), all.eigenvalues[k]);
                    cross_ratios(&truth, &lin, (&pj, lj), (&pk, lk), range)
                };
                for (rho, r) in ratios {
                    println!("{} | {} | {rho} | {r:.3}", j + 1, k + 1);
                }
            }
        }
    }
    if a.get(7).map(String::as_str) == Some("whirl") {
        let axis: Vec<f64> = a
            .get(8)
            .ok_or("whirl needs an axis AX,AY,AZ")?
            .split(',')
            .map(str::parse)
            .collect::<Result<_, _>>()?;
        let axis: [f64; 3] = axis.try_into().map_err(|_| "the axis has 3 components")?;
        println!(
            "mode | ρ | whirl mass truth / warping | centrifugal share kept | free whirl period (s), linear → rotated back"
        );
        for (j, &lambda) in all.eigenvalues.iter().enumerate() {
            let linear = std::f64::consts::TAU / lambda.sqrt();
            for w in whirl(&truth, &lin, &data, &all.mode(j), lambda, range, axis) {
                println!(
                    "{} | {} | {:.4} | {:.4} | {linear:.3} → {:.3}",
                    j + 1,
                    w.rho,
                    w.lateral_ratio,
                    w.share,
                    linear * w.share.sqrt()
                );
            }
        }
    }
    Ok(())
}
