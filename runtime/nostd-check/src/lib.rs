//! Link-time proof that `deepwarp-runtime` is `no_std` without `alloc`.
//!
//! Built alone with `cargo build -p deepwarp-nostd-check --profile nostd` (and once more with
//! `--features warping,net-f32,net-i16,net-i8,circular`). If the runtime (or anything it depends on) pulls in `std`, this fails
//! with a duplicate `panic_impl` lang item; if it needs `alloc`, it fails for want of a global
//! allocator. The exported functions call the real load and step so that they, and everything
//! they reach, are compiled and linked into the static library.
#![no_std]
#![no_main]

use core::panic::PanicInfo;

use deepwarp_runtime::{Load, Real, Scene, required_storage};

#[panic_handler]
fn panic(_info: &PanicInfo) -> ! {
    loop {}
}

/// Touch the runtime's constants.
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_real_size() -> usize {
    core::mem::size_of::<Real>() + deepwarp_runtime::ASSET_MAGIC.len()
}

/// The storage bytes the asset in `bytes` needs, or 0 if it is invalid. Takes a fixed-size
/// array by reference so the check needs no raw pointers (and no `unsafe`).
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_required_bytes(bytes: &[u8; 256]) -> usize {
    required_storage(bytes).map_or(0, |s| s.bytes())
}

/// Loads an asset into fixed-size storage and runs `steps` steps of a uniform field, returning
/// the first output component (or NaN if loading or a step failed).
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_load_and_step(bytes: &[u8; 1024], steps: u32, dt: Real) -> Real {
    let mut reals = [0.0 as Real; 256];
    let mut indices = [0u32; 64];
    let mut out = [0.0 as Real; 24];
    let Ok(mut scene) = Scene::load(bytes, &mut reals, &mut indices) else {
        return Real::NAN;
    };
    let n_out = 3 * scene.output_node_count();
    let Some(out) = out.get_mut(..n_out) else {
        return Real::NAN;
    };
    let forces = [1.0 as Real; 12];
    for k in 0..steps {
        let load = if k % 2 == 0 {
            Load::uniform([0.0, -9.81, 0.0])
        } else {
            match forces.get(..3 * scene.stored_node_count()) {
                Some(f) => Load::forces(f),
                None => Load::NONE,
            }
        };
        if scene.step(dt, load, out).is_err() {
            return Real::NAN;
        }
    }
    out.first().copied().unwrap_or(Real::NAN) + scene.modal_energy()
}

/// Loads a correction network into fixed-size storage and evaluates it once, returning the sum
/// of δu (or NaN if loading or the forward pass failed).
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_net_forward(bytes: &[u8; 4096], input: &[Real; 7]) -> Real {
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
    geodesic: &[Real; 13],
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
    match correct(&wide, 0.5, 0.3, u, w, geodesic, pd, &mut du) {
        Ok(()) => du.iter().sum(),
        Err(_) => Real::NAN,
    }
}

/// Loads an asset into fixed-size storage and runs `steps` steps of a circular field about
/// `axis` through the origin, returning the first output component (or NaN on any error).
#[cfg(feature = "circular")]
#[unsafe(no_mangle)]
pub extern "C" fn deepwarp_check_circular_step(
    bytes: &[u8; 1024],
    axis: &[Real; 3],
    steps: u32,
    dt: Real,
) -> Real {
    let mut reals = [0.0 as Real; 256];
    let mut indices = [0u32; 64];
    let mut out = [0.0 as Real; 24];
    let Ok(mut scene) = Scene::load(bytes, &mut reals, &mut indices) else {
        return Real::NAN;
    };
    let Ok(load) = Load::circular(*axis, [0.0; 3], 2.0) else {
        return Real::NAN;
    };
    let Some(out) = out.get_mut(..3 * scene.output_node_count()) else {
        return Real::NAN;
    };
    for _ in 0..steps {
        if scene.step(dt, load, out).is_err() {
            return Real::NAN;
        }
    }
    out.first().copied().unwrap_or(Real::NAN)
}
