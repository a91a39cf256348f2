#!/usr/bin/env bash
# Fetches the C sources the WebAssembly runtime compiles besides pdeanim's own: zstd's
# decoder and meshoptimizer's index codec. Debian ships neither as wasm nor (meshoptimizer)
# as source in a binary package, so they come from Debian's source packages, through apt
# with a private configuration under the destination folder (the system's apt set-up is
# not touched). Usage: web/fetch_sources.sh DEST   (idempotent; DEST/zstd, DEST/meshoptimizer)
set -euo pipefail
DEST="$(mkdir -p "$1" && cd "$1" && pwd)"  # absolute: apt reads relative paths under /etc/apt
[ -f "$DEST/zstd/lib/zstd.h" ] && [ -f "$DEST/meshoptimizer/src/indexcodec.cpp" ] && exit 0
mkdir -p "$DEST/apt/lists/partial" "$DEST/apt/cache/archives/partial" "$DEST/dl"
K=/usr/share/keyrings/debian-archive-keyring.gpg
# The archive this machine already installs from (its first configured 'deb' URI for the
# release's main suite), asked for sources instead of binaries.
URI=$( { cat /etc/apt/sources.list.d/*.sources 2>/dev/null | awk '/^URIs:/ {print $2}' || true;
        grep -h '^deb ' /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null |
          sed 's/\[[^]]*\]//' | awk '{print $2}' || true; } | grep -v -- '-security' | head -1 || true)
[ -n "$URI" ] || { echo "web/fetch_sources.sh: no apt source configured on this machine" >&2; exit 1; }
. /etc/os-release
cat > "$DEST/apt/sources.list" <<LIST
deb-src [signed-by=$K] $URI ${VERSION_CODENAME:-bookworm} main
LIST
A=(-o Dir::Etc::SourceList="$DEST/apt/sources.list" -o Dir::Etc::SourceParts=/dev/null
   -o Dir::State::Lists="$DEST/apt/lists" -o Dir::Cache="$DEST/apt/cache" -o APT::Sandbox::User=root)
apt-get "${A[@]}" update -qq
# bookworm's versions: the upstream releases of the libzstd-dev and libmeshoptimizer-dev
# this machine links natively (1.5.4 and 0.18; a security update patches the Debian
# revision only, and the mirror serves no security sources).
(cd "$DEST/dl" && apt-get "${A[@]}" source --download-only -qq libzstd meshoptimizer)
rm -rf "$DEST/zstd" "$DEST/meshoptimizer"
mkdir -p "$DEST/zstd" "$DEST/meshoptimizer"
tar xf "$DEST"/dl/libzstd_*.orig.tar.xz -C "$DEST/zstd" --strip-components=1
tar xf "$DEST"/dl/meshoptimizer_*.orig.tar.xz -C "$DEST/meshoptimizer" --strip-components=1
echo "web: sources of $(cd "$DEST/dl" && ls *.dsc | tr "\n" " ")in $DEST"
