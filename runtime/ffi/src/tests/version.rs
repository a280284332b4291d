//! `dw_version`: the ABI and asset-format versions, and its refusals.

use super::*;

#[test]
fn version_reports_the_abi_and_the_asset_format() {
    let (mut abi, mut format) = (0u32, 0u32);
    // SAFETY (test): two writable u32.
    assert_eq!(unsafe { dw_version(&mut abi, &mut format) }, DW_OK);
    assert_eq!(abi, DW_ABI_VERSION);
    assert_eq!(abi >> 16, DW_ABI_VERSION_MAJOR);
    assert_eq!(abi & 0xFFFF, DW_ABI_VERSION_MINOR);
    assert_eq!(format, u32::from(deepwarp_runtime::ASSET_FORMAT_VERSION));
    // An asset's own version field (bytes 4..6) is what the library reads.
    let a = asset(1.0);
    let field = u16::from_le_bytes([a.bytes()[4], a.bytes()[5]]);
    assert_eq!(u32::from(field), format);

    // Either may be NULL.
    let mut only = 0u32;
    // SAFETY (test): one writable u32, one NULL.
    unsafe {
        assert_eq!(dw_version(core::ptr::null_mut(), &mut only), DW_OK);
        assert_eq!(only, format);
        assert_eq!(dw_version(&mut only, core::ptr::null_mut()), DW_OK);
        assert_eq!(only, abi);
        assert_eq!(
            dw_version(core::ptr::null_mut(), core::ptr::null_mut()),
            DW_OK
        );
    }
}

#[test]
fn refused_version_calls_write_nothing() {
    let mut words = [7u32; 4];
    let p = words.as_mut_ptr();
    // SAFETY (test): pointers into `words` (a misaligned one is refused before any write).
    unsafe {
        assert_eq!(
            dw_version(p.cast::<u8>().add(1).cast(), p.add(2)),
            DW_E_STORAGE_MISALIGNED
        );
        assert_eq!(
            dw_version(p, p.cast::<u8>().add(9).cast()),
            DW_E_STORAGE_MISALIGNED
        );
        assert_eq!(dw_version(p.add(1), p.add(1)), DW_E_OVERLAP);
    }
    assert_eq!(words, [7; 4]);
}
