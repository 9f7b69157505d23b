#!/usr/bin/env bash
# Installs, with apt-get, what the aarch64 cross build and its qemu test need (run as root):
#   rustc-web, cargo-web              Debian's Rust toolchain (/usr/bin/rustc, /usr/bin/cargo); the
#                                     rustup toolchain on this machine has no aarch64 std and the
#                                     network cannot reach static.rust-lang.org to add one
#   libstd-rust-web-dev:arm64         the aarch64 std for that rustc (the versions must match)
#   qemu-user-static                  runs the aarch64 Python of the test root filesystem
#   mmdebstrap                        builds that root filesystem (Debian bullseye, arm64)
#   binutils-aarch64-linux-gnu        aarch64-linux-gnu-objdump, to read the wheel's GLIBC needs
# The linker is zig (ziglang from PyPI, see wheel.sh), so no aarch64 gcc or sysroot is needed.
# Does nothing when everything is already there, so reruns cost no apt-get update.
set -euo pipefail

packages=(rustc-web cargo-web libstd-rust-web-dev:arm64 qemu-user-static mmdebstrap
  binutils-aarch64-linux-gnu)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q '^install ok installed$' || missing+=("$p")
done

if [ "${#missing[@]}" -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "deps.sh: missing ${missing[*]}; run as root so apt-get can install them" >&2
    exit 1
  fi
  echo "deps.sh: installing ${missing[*]}"
  dpkg --print-foreign-architectures | grep -qx arm64 || dpkg --add-architecture arm64
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${packages[@]}" >/dev/null
fi

# Debian's rustc must match the aarch64 std it links against, or rustc reports
# "can't find crate for std" / "found crate compiled by an incompatible version".
host=$(dpkg-query -W -f='${Version}' rustc-web)
target=$(dpkg-query -W -f='${Version}' libstd-rust-web-dev:arm64)
if [ "$host" != "$target" ]; then
  echo "deps.sh: rustc-web $host does not match libstd-rust-web-dev:arm64 $target" >&2
  exit 1
fi
echo "deps.sh: $(/usr/bin/rustc --version), aarch64 std $target, $(qemu-aarch64-static --version | head -n 1)"
