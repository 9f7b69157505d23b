#!/usr/bin/env bash
# Cross-builds the abi3 (CPython >= 3.8) manylinux2014_aarch64 wheel for the Jetson AGX Xavier
# (JetPack 5: Ubuntu 20.04, glibc 2.31, Python 3.8) on this x86_64 machine, into dist/aarch64/,
# and checks it: the extension is an aarch64 ELF and needs no glibc symbol newer than 2.17.
#
#   Rust      Debian's rustc-web/cargo-web (/usr/bin) with libstd-rust-web-dev:arm64 (deps.sh);
#             rustup's toolchain earlier on PATH has no aarch64 std, so it must not be picked up.
#   linker    zig (ziglang from PyPI, in the project's .venv) through `maturin --zig`; zig links
#             against glibc 2.17 stubs, so the wheel is manylinux2014 rather than manylinux_2_36
#             (this machine's glibc), which JetPack 5 would reject.
#   Python    none for the target: abi3 needs no target interpreter.
#
# Usage: scripts/aarch64/wheel.sh [VENV]   (the Makefile passes .venv, with maturin installed)
set -euo pipefail
cd "$(dirname "$0")/../.."

venv=${1:-.venv}
target=aarch64-unknown-linux-gnu
out=dist/aarch64
# Pinned: a zig that cargo-zigbuild (inside maturin) is tested with.
zig_req="ziglang==0.13.0"
max_glibc=2.17

"$venv/bin/python" -m pip install -q "$zig_req"

# Debian's toolchain first; never let maturin try to install Rust targets through rustup.
export PATH="$PWD/$venv/bin:/usr/bin:$PATH"
export RUSTC=/usr/bin/rustc CARGO=/usr/bin/cargo
unset RUSTUP_TOOLCHAIN
export MATURIN_NO_INSTALL_RUST=1
# Its own target folder, so this rustc's artefacts never mix with the host toolchain's.
export CARGO_TARGET_DIR="$PWD/target/aarch64"
# Two shared cores on the build machines; override with CARGO_BUILD_JOBS=N.
export CARGO_BUILD_JOBS="${CARGO_BUILD_JOBS:-1}"
# Maturin would otherwise look for a host interpreter to tag the wheel; abi3 needs none.
unset PYO3_PYTHON VIRTUAL_ENV

echo "wheel.sh: $(rustc --version), $(cargo --version), zig $("$venv/bin/python" -m ziglang version)"
rm -rf "$out"
"$venv/bin/maturin" build --release --locked --target "$target" --zig \
  --compatibility manylinux2014 --out "$out"

shopt -s nullglob
wheels=("$out"/octopath-*-cp38-abi3-*manylinux2014_aarch64*.whl)
if [ "${#wheels[@]}" -ne 1 ]; then
  echo "wheel.sh: expected one cp38-abi3 manylinux2014_aarch64 wheel in $out, found:" >&2
  ls -l "$out" >&2
  exit 1
fi
wheel=${wheels[0]}

# Check the extension module inside the wheel: architecture and the newest GLIBC_x.y it needs.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
unzip -l "$wheel"
unzip -q "$wheel" -d "$tmp"
so=$(find "$tmp" -name '_core*.so')
file_out=$(readelf -h "$so" | grep -E 'Machine:')
echo "wheel.sh: $(basename "$so"): $file_out"
echo "$file_out" | grep -q AArch64 || { echo "wheel.sh: $so is not an aarch64 ELF" >&2; exit 1; }
need=$(aarch64-linux-gnu-objdump -T "$so" | grep -Eo 'GLIBC_[0-9]+(\.[0-9]+)*' | sed 's/GLIBC_//' |
  sort -uV | tail -n 1)
echo "wheel.sh: $(basename "$wheel"): newest glibc symbol GLIBC_$need (limit $max_glibc)"
if [ "$(printf '%s\n%s\n' "$need" "$max_glibc" | sort -V | tail -n 1)" != "$max_glibc" ]; then
  echo "wheel.sh: the extension needs GLIBC_$need, newer than $max_glibc" >&2
  exit 1
fi
echo "wheel.sh: built $wheel"
