#!/usr/bin/env bash
# Installs the build into a temporary prefix and builds a C consumer against the installed
# tree three ways: CMake's find_package (shared and static) and pkg-config. Each must give
# the same positions on FILE; libpdeanim.so must export only pdeanim_* symbols.
#   check.sh BUILD_DIR FILE.pdeanim
set -euo pipefail
build=$1 file=$2
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
test -f "$tmp/prefix/include/pdeanim.h"
lib=$(ls "$tmp"/prefix/lib*/libpdeanim.so.* 2>/dev/null | head -1)
test -n "$lib" || { echo "no versioned libpdeanim.so installed"; exit 1; }
bad=$(nm -D --defined-only "$lib" | awk '$2 ~ /^[TDBRW]$/ {print $3}' | grep -v '^pdeanim_' | grep -v '^PDEANIM_' || true)
if [ -n "$bad" ]; then echo "libpdeanim.so exports more than the C API:"; echo "$bad" | head; exit 1; fi
cmake -S "$here" -B "$tmp/consumer" -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$tmp/consumer" >/dev/null
libdir=$(dirname "$lib")
a=$(LD_LIBRARY_PATH="$libdir" "$tmp/consumer/consumer_shared" "$file")
b=$("$tmp/consumer/consumer_static" "$file")
export PKG_CONFIG_PATH="$libdir/pkgconfig"
cc -o "$tmp/consumer_pc" "$here/consumer.c" $(pkg-config --cflags --libs pdeanim)
c=$(LD_LIBRARY_PATH="$libdir" "$tmp/consumer_pc" "$file")
cc -o "$tmp/consumer_pc_static" "$here/consumer.c" $(pkg-config --cflags pdeanim) "$libdir/libpdeanim.a" \
  $(pkg-config --static --libs-only-l pdeanim | sed 's/-lpdeanim //')
d=$("$tmp/consumer_pc_static" "$file")
echo "shared: $a; static: $b; pkg-config: $c; pkg-config static: $d"
[ "$a" = "$b" ] && [ "$a" = "$c" ] && [ "$a" = "$d" ] || { echo "the consumers disagree"; exit 1; }
case "$a" in 0\ *) echo "no vertices"; exit 1;; esac
