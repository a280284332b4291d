//! Link-time proof that `deepwarp-runtime` is `no_std` without `alloc`.
//!
//! Built alone with `cargo build -p deepwarp-nostd-check --profile nostd` (and once more with
//! `--features warping,net-f32,net-i16,net-i8,circular`). If the runtime (or anything it depends on) pulls in `std`, this fails
//! with a duplicate `panic_impl` lang item; if it needs `alloc`, it fails for want of a global
//! allocator. The exported functions call the real load and step (the borrowed `Model` with its
//! `State`, under every kind of load, Φ in every precision; the render mesh's positions and
//! normals) and the asset writer with the Φ
//! narrowing helpers, so that they, and everything they
//! reach, are compiled and linked into the static library.
#![no_std]
#![no_main]

use core::panic::PanicInfo;

use deepwarp_runtime::model::{narrow_rows_f16, quantize_rows_i16};
use deepwarp_runtime::{
    Aligned, AssetWriter, Load, ModeSections, Model, NodeSections, PhiRows, Prepared, Real, State,
};

#[panic_handler]
fn panic(_info: &PanicInfo) -> ! {
    loop {}
}

/// Touch the runtime's constants.
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_real_size() -> usize {
    core::mem::size_of::<Real>() + deepwarp_runtime::ASSET_MAGIC.len()
}

/// The state words the asset in `bytes[..len]` needs, or 0 if it is invalid. Takes a
/// fixed-size array by reference so the check needs no raw pointers (and no `unsafe`).
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_state_len(bytes: &Aligned<[u8; 4096]>, len: usize) -> usize {
    bytes
        .0
        .get(..len)
        .and_then(|b| Model::from_bytes(b).ok())
        .map_or(0, |m| m.state_len())
}

/// One step of the model in `bytes[..len]`, then its render mesh deformed into a vertex
/// buffer of stride 6 and its normals: the sum of the first vertex's position and normal
/// (NaN if the model has no render mesh or a call failed).
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_render(bytes: &Aligned<[u8; 4096]>, len: usize, dt: Real) -> Real {
    let Some(Ok(model)) = bytes.0.get(..len).map(Model::from_bytes) else {
        return Real::NAN;
    };
    let mut shared = [0.0 as Real; 1024];
    let Ok(prepared) = Prepared::new(&model, &mut shared) else {
        return Real::NAN;
    };
    let mut words = [0.0 as Real; 2048];
    let Ok(mut state) = State::new(&model, &prepared, &mut words) else {
        return Real::NAN;
    };
    let mut out = [0.0 as Real; 24];
    let Some(out) = out.get_mut(..model.output_len()) else {
        return Real::NAN;
    };
    if model
        .step(&mut state, dt, Load::uniform([0.0, -9.81, 0.0]), out)
        .is_err()
    {
        return Real::NAN;
    }
    let mut vertices = [0.0 as Real; 6 * 64];
    let mut normals = [0.0 as Real; 3 * 64];
    let rendered = model
        .render_positions(out, &mut vertices, 6)
        .and_then(|()| model.render_normals(&vertices, 6, &mut normals, 3));
    match rendered {
        Ok(()) => vertices.iter().take(3).chain(normals.iter().take(3)).sum(),
        Err(_) => Real::NAN,
    }
}

/// Runs `steps` steps of alternating uniform and per-node loads on the model in
/// `bytes[..len]`, returning the first output component plus the modal energy (or NaN if
/// loading or a step failed).
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_forces_step(
    bytes: &Aligned<[u8; 4096]>,
    len: usize,
    steps: u32,
    dt: Real,
) -> Real {
    let Some(Ok(model)) = bytes.0.get(..len).map(Model::from_bytes) else {
        return Real::NAN;
    };
    let mut shared = [0.0 as Real; 1024];
    let Ok(prepared) = Prepared::new(&model, &mut shared) else {
        return Real::NAN;
    };
    let mut words = [0.0 as Real; 2048];
    let Ok(mut state) = State::new(&model, &prepared, &mut words) else {
        return Real::NAN;
    };
    let mut out = [0.0 as Real; 24];
    let Some(out) = out.get_mut(..model.output_len()) else {
        return Real::NAN;
    };
    let forces = [1.0 as Real; 12];
    for k in 0..steps {
        let load = if k % 2 == 0 {
            Load::uniform([0.0, -9.81, 0.0])
        } else {
            match forces.get(..model.force_len()) {
                Some(f) => Load::forces(f),
                None => Load::NONE,
            }
        };
        if model.step(&mut state, dt, load, out).is_err() {
            return Real::NAN;
        }
    }
    out.first().copied().unwrap_or(Real::NAN) + state.modal_energy(&model).unwrap_or(Real::NAN)
}

/// Loads a correction network into fixed-size storage and evaluates it once, returning the sum
/// of δu (or NaN if loading or the forward pass failed).
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_net_forward(
    bytes: &[u8; 4096],
    input: &[Real; deepwarp_runtime::net::INPUTS],
) -> Real {
    use deepwarp_runtime::net::Net;
    let mut reals = [0.0 as Real; 1024];
    let mut i16s = [0i16; 1024];
    let mut i8s = [0i8; 1024];
    let Ok(net) = Net::load(bytes, &mut reals, &mut i16s, &mut i8s) else {
        return Real::NAN;
    };
    let mut out = [0.0 as Real; 3];
    match net.forward(input, &mut out) {
        Ok(()) => out.iter().sum(),
        Err(_) => Real::NAN,
    }
}

/// Loads a correction network, widens its weights and runs the batched correction over 13
/// nodes (one batch and a tail), returning the sum of δu (or NaN on any error).
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_batch_correct(
    bytes: &[u8; 4096],
    u: &[Real; 39],
    w: &[Real; 39],
    gh: &[Real; 26],
    pd: &[Real; 26],
) -> Real {
    use deepwarp_runtime::batch::{correct, widen_weights};
    use deepwarp_runtime::net::Net;
    let mut reals = [0.0 as Real; 1024];
    let mut i16s = [0i16; 1024];
    let mut i8s = [0i8; 1024];
    let Ok(net) = Net::load(bytes, &mut reals, &mut i16s, &mut i8s) else {
        return Real::NAN;
    };
    let mut wide = [0.0 as Real; 2048];
    let Ok(wide) = widen_weights(&net, &mut wide) else {
        return Real::NAN;
    };
    let mut du = [0.0 as Real; 39];
    match correct(&wide, 0.5, 0.3, u, w, gh, pd, &mut du) {
        Ok(()) => du.iter().sum(),
        Err(_) => Real::NAN,
    }
}

/// Runs `steps` steps of a circular field about `axis` through the origin on the model in
/// `bytes[..len]`, returning the first output component (or NaN on any error).
#[cfg(feature = "circular")]
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_circular_step(
    bytes: &Aligned<[u8; 4096]>,
    len: usize,
    axis: &[Real; 3],
    steps: u32,
    dt: Real,
) -> Real {
    let Some(Ok(model)) = bytes.0.get(..len).map(Model::from_bytes) else {
        return Real::NAN;
    };
    let mut shared = [0.0 as Real; 1024];
    let Ok(prepared) = Prepared::new(&model, &mut shared) else {
        return Real::NAN;
    };
    let mut words = [0.0 as Real; 2048];
    let Ok(mut state) = State::new(&model, &prepared, &mut words) else {
        return Real::NAN;
    };
    let Ok(load) = Load::circular(*axis, [0.0; 3], 2.0) else {
        return Real::NAN;
    };
    let mut out = [0.0 as Real; 24];
    let Some(out) = out.get_mut(..model.output_len()) else {
        return Real::NAN;
    };
    for _ in 0..steps {
        if model.step(&mut state, dt, load, out).is_err() {
            return Real::NAN;
        }
    }
    out.first().copied().unwrap_or(Real::NAN)
}

/// Writes a one-mode, one-node model asset into `out`, returning its length (0 on error).
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_write_model(out: &mut Aligned<[u8; 512]>) -> usize {
    let modes = ModeSections {
        eigenvalues: &[4.0],
        damping: &[0.1],
        mode_rows: &[0.0, 1.0, 0.0],
        uniform_projection: &[0.0, 0.5, 0.0],
    };
    let nodes = NodeSections {
        masses: &[0.25],
        rest_positions: &[1.0, 0.0, 0.0],
        node_ids: &[0],
        output_nodes: &[0],
    };
    AssetWriter::new(modes, nodes)
        .write(&mut out.0)
        .unwrap_or(0)
}

/// As [`deepwarp_check_write_model`] with Φ narrowed on the target: `precision` 1 binary16,
/// 2 i16 with per-mode scales, anything else f32. Returns the length (0 on error).
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_write_model_phi(
    out: &mut Aligned<[u8; 512]>,
    precision: u16,
) -> usize {
    let rows: [Real; 3] = [0.0, 1.0, 0.0];
    let mut halves = [0u16; 3];
    let mut shorts = [0i16; 3];
    let mut scales = [0.0 as Real; 1];
    let phi = match precision {
        1 if narrow_rows_f16(&rows, &mut halves).is_ok() => PhiRows::F16(&halves),
        2 if quantize_rows_i16(&rows, 1, &mut shorts, &mut scales).is_ok() => PhiRows::I16 {
            rows: &shorts,
            scales: &scales,
        },
        _ => PhiRows::F32(&rows),
    };
    let modes = ModeSections {
        eigenvalues: &[4.0],
        damping: &[0.1],
        mode_rows: &[],
        uniform_projection: &[0.0, 0.5, 0.0],
    };
    let nodes = NodeSections {
        masses: &[0.25],
        rest_positions: &[1.0, 0.0, 0.0],
        node_ids: &[0],
        output_nodes: &[0],
    };
    AssetWriter::new(modes, nodes)
        .phi_rows(phi)
        .write(&mut out.0)
        .unwrap_or(0)
}

/// Borrows the model asset in `bytes[..len]` in place, makes a state in fixed-size storage
/// and runs `steps` steps of a uniform field, returning the first output component plus the
/// modal energy (or NaN if anything failed).
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_model_step(
    bytes: &Aligned<[u8; 4096]>,
    len: usize,
    steps: u32,
    dt: Real,
) -> Real {
    let Some(bytes) = bytes.0.get(..len) else {
        return Real::NAN;
    };
    let Ok(model) = Model::from_bytes(bytes) else {
        return Real::NAN;
    };
    let mut shared = [0.0 as Real; 1024];
    let Ok(prepared) = Prepared::new(&model, &mut shared) else {
        return Real::NAN;
    };
    let mut words = [0.0 as Real; 2048];
    let Ok(mut state) = State::new(&model, &prepared, &mut words) else {
        return Real::NAN;
    };
    let mut out = [0.0 as Real; 24];
    let Some(out) = out.get_mut(..model.output_len()) else {
        return Real::NAN;
    };
    for k in 0..steps {
        let load = Load::uniform([0.0, -9.81, 0.0]);
        let result = if k % 2 == 0 {
            model.step(&mut state, dt, load, out)
        } else {
            model.step_linear(&mut state, dt, load, out)
        };
        if result.is_err() {
            return Real::NAN;
        }
    }
    out.first().copied().unwrap_or(Real::NAN) + state.modal_energy(&model).unwrap_or(Real::NAN)
}
