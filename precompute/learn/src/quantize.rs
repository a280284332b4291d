//! Symmetric per-output-channel weight quantization (ARCHITECTURE.md step 9).
//!
//! For each row W_o of a layer (one output channel) with `M_o = max_j |W_oj|`:
//!
//! ```text
//! s_o = M_o / q_max,   Q_oj = round(W_oj / s_o) ∈ [−q_max, q_max]
//! ```
//!
//! with q_max = 32767 (i16) or 127 (i8). The scale is rounded to f32 first and Q computed from
//! the rounded scale, so the runtime's `s_o · Q_oj` is the nearest representable value to
//! W_oj: the error per weight is at most s_o / 2 = M_o / (2 q_max). Per-channel (not
//! per-layer) scales matter because rows differ by an order of magnitude in a trained net; a
//! layer-wide scale would spend the few i8 levels of small rows on the largest row. A zero row
//! gets s = 1 and Q = 0.

/// Quantizes one row: `(Q, s)` with `s · Q ≈ row`, |Q| ≤ `qmax`.
///
/// # Panics
/// If `qmax` is not positive (an internal misuse).
pub fn quantize_row(row: &[f64], qmax: i32) -> (Vec<i32>, f32) {
    assert!(qmax > 0);
    let m = row.iter().fold(0.0f64, |m, w| m.max(w.abs()));
    let scale = if m > 0.0 {
        (m / f64::from(qmax)) as f32
    } else {
        1.0
    };
    // A row so small that its scale underflows f32 is quantized to zero.
    let scale = if scale > 0.0 && scale.is_finite() {
        scale
    } else {
        1.0
    };
    let s = f64::from(scale);
    let q = row
        .iter()
        .map(|w| ((w / s).round() as i32).clamp(-qmax, qmax))
        .collect();
    (q, scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_channel_error_is_half_a_step_and_extremes_are_exact() {
        let row = [0.5, -1.25, 0.001, 0.0, 1.0];
        for qmax in [127, 32767] {
            let (q, s) = quantize_row(&row, qmax);
            assert_eq!(q[1], -qmax, "the largest magnitude maps to ±qmax");
            assert_eq!(q[3], 0);
            for (w, &qi) in row.iter().zip(&q) {
                let back = f64::from(s) * f64::from(qi);
                assert!((back - w).abs() <= 0.5 * f64::from(s) * (1.0 + 1e-6));
            }
        }
        let (q, s) = quantize_row(&[0.0; 4], 127);
        assert_eq!((q, s), (vec![0; 4], 1.0));
    }
}
