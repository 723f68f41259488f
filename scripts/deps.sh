#!/usr/bin/env bash
# Installs (as root) or names (otherwise) the Debian packages octrace builds with; with --tests,
# also those only the tests use (qemu-user: the binary run on an x86-64 without AVX).
set -euo pipefail
packages=(cmake g++ make pkg-config zlib1g-dev libfmt-dev libcli11-dev libstb-dev libtinyobjloader-dev libtinygltf-dev libxxhash-dev libgtest-dev libbenchmark-dev libembree-dev clang libclang-rt-14-dev)
if [ "${1:-}" = --tests ]; then packages+=(qemu-user); fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null; then
  echo "octrace: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >&2
  apt-get install -y -qq "${missing[@]}" >&2
else
  echo "octrace: missing Debian packages: ${missing[*]}" >&2
  echo "install them with:  sudo apt-get install ${missing[*]}" >&2
  exit 1
fi
