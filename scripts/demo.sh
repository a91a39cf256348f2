#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the built-in default input:
# the XPBD twist-bar scene is simulated, encoded to a bounded error, verified, decoded,
# compared with Draco per frame and glTF morph targets, and plotted (build/demo/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j2 --target pdeanim
build/bin/pdeanim demo --out-dir build/demo "$@"
