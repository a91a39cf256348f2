#!/usr/bin/env bash
# Installs the Debian packages pdeanim needs, only if some are missing.
set -euo pipefail
PKGS="cmake g++ make pkg-config libeigen3-dev libzstd-dev libxxhash-dev libdraco-dev libtinygltf-dev libmeshoptimizer-dev
      libgtest-dev libcli11-dev nlohmann-json3-dev clang libclang-rt-14-dev"
missing=""
for p in $PKGS; do
  dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"
done
if [ -n "$missing" ]; then
  echo "deps: installing$missing"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
fi
