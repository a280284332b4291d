#!/usr/bin/env bash
# Builds the C ABI of the DeepWarp runtime and installs it under PREFIX:
#
#     runtime/ffi/install.sh PREFIX
#
#     PREFIX/include/deepwarp.h
#     PREFIX/lib/libdeepwarp_ffi.a, libdeepwarp_ffi.so (.dylib on macOS)
#     PREFIX/lib/pkgconfig/deepwarp.pc              pkg-config --cflags --libs deepwarp
#     PREFIX/lib/cmake/deepwarp/deepwarpConfig.cmake, deepwarpConfigVersion.cmake
#                                                   find_package(deepwarp), deepwarp::deepwarp
#
# The library is built with `cargo build -p deepwarp-ffi --profile ffi` ($CARGO, else cargo;
# $CARGO_TARGET_DIR is honoured). The package files come from the templates in
# runtime/ffi/pkg/ and find the prefix from their own folder, so the tree may be moved.
set -euo pipefail

if [ $# -ne 1 ] || [ -z "$1" ]; then
  echo "usage: $0 PREFIX" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
mkdir -p "$1"
prefix=$(cd "$1" && pwd)
cargo=${CARGO:-cargo}

"$cargo" build -p deepwarp-ffi --profile ffi --manifest-path "$root/Cargo.toml"

# Where cargo put the libraries, and the crate's version.
metadata=$("$cargo" metadata --format-version 1 --no-deps --manifest-path "$root/Cargo.toml")
target=$(printf '%s' "$metadata" | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')
pkgid=$("$cargo" pkgid -p deepwarp-ffi --manifest-path "$root/Cargo.toml")
version=${pkgid##*[#@]}
libs=$target/ffi
case "$(uname -s)" in
  Darwin) shared=libdeepwarp_ffi.dylib ;;
  *) shared=libdeepwarp_ffi.so ;;
esac
static=libdeepwarp_ffi.a
for f in "$libs/$shared" "$libs/$static"; do
  [ -f "$f" ] || { echo "error: $f was not built" >&2; exit 1; }
done

# The ABI version, from the header (what dw_version reports).
header=$here/include/deepwarp.h
abi_major=$(sed -n 's/^#define DW_ABI_VERSION_MAJOR \([0-9]*\)u$/\1/p' "$header")
abi_minor=$(sed -n 's/^#define DW_ABI_VERSION_MINOR \([0-9]*\)u$/\1/p' "$header")
[ -n "$abi_major" ] && [ -n "$abi_minor" ] || { echo "error: no ABI version in $header" >&2; exit 1; }
pointer=$(( $(getconf LONG_BIT) / 8 ))

fill() {
  sed -e "s|@VERSION@|$version|g" -e "s|@SHARED_LIB@|$shared|g" -e "s|@STATIC_LIB@|$static|g" \
    -e "s|@ABI_MAJOR@|$abi_major|g" -e "s|@ABI_MINOR@|$abi_minor|g" \
    -e "s|@SIZEOF_VOID_P@|$pointer|g" "$1" > "$2"
}

install -d "$prefix/include" "$prefix/lib/pkgconfig" "$prefix/lib/cmake/deepwarp"
install -m 644 "$header" "$prefix/include/deepwarp.h"
install -m 644 "$libs/$static" "$prefix/lib/$static"
install -m 755 "$libs/$shared" "$prefix/lib/$shared"
fill "$here/pkg/deepwarp.pc.in" "$prefix/lib/pkgconfig/deepwarp.pc"
fill "$here/pkg/deepwarpConfig.cmake.in" "$prefix/lib/cmake/deepwarp/deepwarpConfig.cmake"
fill "$here/pkg/deepwarpConfigVersion.cmake.in" \
  "$prefix/lib/cmake/deepwarp/deepwarpConfigVersion.cmake"
echo "installed deepwarp $version (ABI $abi_major.$abi_minor) under $prefix"
