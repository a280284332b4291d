//! CRC-32/IEEE (the zlib / PNG / Ethernet checksum) over the asset payload.
//!
//! Reflected polynomial 0xEDB8_8320, initial value and final XOR 0xFFFF_FFFF; the check value of
//! the ASCII bytes `"123456789"` is 0xCBF4_3926. The 256-entry table is built at compile time
//! (`const fn`), so the checksum needs neither allocation nor a runtime initialisation step, and
//! costs one table look-up per byte.

/// The reflected IEEE 802.3 polynomial.
const POLY: u32 = 0xEDB8_8320;

/// One entry per byte value: the CRC remainder of that byte alone, shifted through 8 rounds.
const TABLE: [u32; 256] = build_table();

const fn build_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut n = 0;
    while n < 256 {
        let mut c = n as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 { POLY ^ (c >> 1) } else { c >> 1 };
            k += 1;
        }
        table[n] = c;
        n += 1;
    }
    table
}

/// CRC-32/IEEE of `bytes`.
///
/// The host writer uses this same function, so writer and reader cannot disagree on the
/// variant.
pub fn crc32(bytes: &[u8]) -> u32 {
    !crc32_update(!0u32, bytes)
}

/// Feeds `bytes` into a running CRC register `c` (start with `!0`, finish with `!c`), so a
/// checksum can cover several disjoint ranges: the model asset's CRC skips its own field.
pub(crate) fn crc32_update(mut c: u32, bytes: &[u8]) -> u32 {
    for &b in bytes {
        // The index is a u8 widened to usize, always < 256: the look-up cannot go out of range.
        c = TABLE[usize::from((c as u8) ^ b)] ^ (c >> 8);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
        // zlib's crc32 of "The quick brown fox jumps over the lazy dog".
        assert_eq!(
            crc32(b"The quick brown fox jumps over the lazy dog"),
            0x414F_A339
        );
    }

    /// Bit-at-a-time reference: the table must agree with the plain shift register.
    #[test]
    fn table_matches_bitwise_definition() {
        let data: [u8; 64] = core::array::from_fn(|i| (i as u8).wrapping_mul(37).wrapping_add(11));
        let mut c = !0u32;
        for &b in &data {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 { POLY ^ (c >> 1) } else { c >> 1 };
            }
        }
        assert_eq!(crc32(&data), !c);
    }
}
