#!/usr/bin/env bash
# Builds (once) the arm64 Debian bullseye root filesystem the aarch64 wheel is tested in, and
# prints its path. Bullseye has glibc 2.31, JetPack 5's (Ubuntu 20.04) level; its Python is 3.9,
# fine for an abi3-py38 wheel.
#
# mmdebstrap's extract variant only unpacks the packages (no maintainer scripts, which would need
# binfmt_misc to run arm64 binaries); python3.9 needs none of them. Python packages are not
# installed here: test.sh installs the wheel and NumPy into the tree with the host's pip.
# The tree is cached under target/ and rebuilt only when this recipe changes.
set -euo pipefail
cd "$(dirname "$0")/../.."

dir=${AARCH64_ROOTFS:-$PWD/target/aarch64-rootfs}
suite=bullseye
mirror=http://deb.debian.org/debian
include=python3.9
recipe="$suite $mirror $include $(qemu-aarch64-static --version | head -n 1)"

if [ -f "$dir/.octopath-recipe" ] && [ "$(cat "$dir/.octopath-recipe")" = "$recipe" ]; then
  echo "$dir"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "rootfs.sh: mmdebstrap --mode=root and chroot need root" >&2
  exit 1
fi
rm -rf "$dir" "$dir.new"
mkdir -p "$(dirname "$dir")"
# Built beside the cache and moved into place, so an interrupted build leaves no half tree.
mmdebstrap --quiet --mode=root --variant=extract --architectures=arm64 --include="$include" \
  "$suite" "$dir.new" "$mirror" >&2
# The emulator, called explicitly inside the chroot (binfmt_misc is not mounted here).
cp /usr/bin/qemu-aarch64-static "$dir.new/usr/bin/"
echo "$recipe" > "$dir.new/.octopath-recipe"
mv "$dir.new" "$dir"
echo "rootfs.sh: built $dir ($(du -sh "$dir" | cut -f1))" >&2
echo "$dir"
