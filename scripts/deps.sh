#!/usr/bin/env bash
# Installs the Debian packages pdeanim needs, only if some are missing (blender and
# python3-numpy, which its glTF exporter imports, for the add-on tests in blender/; Debian's
# python3-distributed for the Dask run of scripts/dask_encode.py).
set -euo pipefail
PKGS="cmake g++ make pkg-config libeigen3-dev libzstd-dev libxxhash-dev libdraco-dev libtinygltf-dev libmeshoptimizer-dev
      libgtest-dev libcli11-dev nlohmann-json3-dev clang libclang-rt-14-dev gltfpack nodejs
      blender python3-numpy emscripten node-acorn chromium python3-distributed"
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

# The glTF tests' outside tools (tests/cli/test_gltf.cpp skips them, saying so, when absent):
# the Khronos glTF-Validator and @gltf-transform/core from npm, into a project-local
# folder (never global). An unreachable registry is a warning, not a failure.
NODE_TOOLS_DIR="${NODE_TOOLS_DIR:-$(cd "$(dirname "$0")/.." && pwd)/build/node_tools}"
if ! command -v npm >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends npm >/dev/null 2>&1 ||
    echo "deps: warning: npm is not available; the glTF validator tests will be skipped"
fi
if command -v npm >/dev/null 2>&1 && [ ! -d "$NODE_TOOLS_DIR/node_modules/gltf-validator" -o ! -d "$NODE_TOOLS_DIR/node_modules/@gltf-transform/core" ]; then
  mkdir -p "$NODE_TOOLS_DIR"
  if timeout 300 npm install --no-audit --no-fund --silent --prefix "$NODE_TOOLS_DIR" gltf-validator @gltf-transform/core@4 >/dev/null 2>&1; then
    echo "deps: npm packages in $NODE_TOOLS_DIR"
  else
    echo "deps: warning: npm install failed (registry unreachable?); the glTF validator tests will be skipped"
  fi
fi

# web/: the WebAssembly build's C sources (zstd's decoder, meshoptimizer's index codec,
# from Debian's source packages) and the browser tests' npm packages (puppeteer-core,
# three; pinned in web/package-lock.json). Both are required: a failure stops here.
bash "$(dirname "$0")/../web/fetch_sources.sh" "$(cd "$(dirname "$0")/.." && pwd)/build/web_src"
WEB_DIR="$(cd "$(dirname "$0")/../web" && pwd)"
if [ ! -d "$WEB_DIR/node_modules/puppeteer-core" ] || [ ! -d "$WEB_DIR/node_modules/three" ]; then
  timeout 300 npm ci --no-audit --no-fund --silent --prefix "$WEB_DIR"
  echo "deps: web npm packages in $WEB_DIR/node_modules"
fi
