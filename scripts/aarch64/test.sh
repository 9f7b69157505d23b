#!/usr/bin/env bash
# Tests the aarch64 wheel (dist/aarch64/, from wheel.sh) in an arm64 Debian bullseye root under
# qemu, against the x86_64 build in the project's .venv: smoke.py runs on both and its results
# must agree (bit for bit where the computation is pure arithmetic; see smoke.py).
#
# The wheel is installed into the root with the HOST's pip, told the target platform
# (--platform manylinux2014_aarch64 --python-version 3.9): pip then checks the wheel's tags and
# resolves its dependencies for that platform, and nothing slow runs under emulation. NumPy is
# pinned to 1.24.4, the newest for Python 3.8, i.e. what JetPack 5's pip installs.
#
# Usage: scripts/aarch64/test.sh [VENV]   (the Makefile passes .venv, with octopath installed)
set -euo pipefail
cd "$(dirname "$0")/../.."

venv=${1:-.venv}
numpy_req="numpy==1.24.4"
results=target/aarch64-smoke
pip=("$venv/bin/python" -m pip --disable-pip-version-check)

shopt -s nullglob
wheels=(dist/aarch64/octopath-*-cp38-abi3-*manylinux2014_aarch64*.whl)
if [ "${#wheels[@]}" -ne 1 ]; then
  echo "test.sh: expected one aarch64 wheel in dist/aarch64 (run make wheel-aarch64)" >&2
  exit 1
fi
wheel=${wheels[0]}

# The Jetson's interpreter is CPython 3.8: pip must accept the wheel there too.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"${pip[@]}" download -q --no-deps --dest "$tmp" --only-binary=:all: \
  --platform manylinux2014_aarch64 --python-version 3.8 --implementation cp --abi cp38 "$wheel"
echo "test.sh: pip accepts $(basename "$wheel") for CPython 3.8 on manylinux2014_aarch64"

root=$(scripts/aarch64/rootfs.sh)

# A fresh site folder each run: the wheel and its dependencies for bullseye's CPython 3.9.
# (--target ignores what the host's venv has installed; --no-warn-conflicts silences pip comparing
# the two anyway.)
site=/opt/octopath
rm -rf "${root:?}$site" "$root/opt/smoke"
mkdir -p "$root/opt/smoke"
"${pip[@]}" install -q --no-warn-conflicts --target "$root$site" --only-binary=:all: \
  --platform manylinux2014_aarch64 --python-version 3.9 --implementation cp --abi cp39 \
  "$numpy_req" "$wheel"
cp scripts/aarch64/smoke.py "$root/opt/smoke/"
# The real Pandar40P revolution (decoded PCD) and its calibration, for the octree case.
capture=../shared/data/lidar/pandar40p
mkdir -p "$root/opt/smoke/shared/data/lidar/pandar40p"
cp "$capture"/*.pcd "$capture/Pandar40P.csv" "$root/opt/smoke/shared/data/lidar/pandar40p/"

mkdir -p "$results"
echo "test.sh: smoke.py on x86_64 ($venv)"
"$venv/bin/python" scripts/aarch64/smoke.py run "$results/x86_64.json"

echo "test.sh: smoke.py on aarch64 (qemu, bullseye, $(basename "$wheel"))"
# qemu is called explicitly (no binfmt_misc); a clean environment, the site folder on the path.
env -i PATH=/usr/bin:/bin PYTHONPATH="$site" PYTHONDONTWRITEBYTECODE=1 \
  "$(command -v chroot)" "$root" /usr/bin/qemu-aarch64-static /usr/bin/python3.9 \
  /opt/smoke/smoke.py run /opt/smoke/aarch64.json --shared /opt/smoke/shared
cp "$root/opt/smoke/aarch64.json" "$results/aarch64.json"

"$venv/bin/python" scripts/aarch64/smoke.py compare "$results/x86_64.json" "$results/aarch64.json"
