#!/usr/bin/env bash
# Installs the build into a temporary prefix, then configures, builds and runs a separate project
# that finds it with find_package(collinear). Arguments: <build dir> <source dir>.
set -euo pipefail
build="$1"; src="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log"
cmake -S "$src/tests/consumer" -B "$tmp/consumer" -DCMAKE_PREFIX_PATH="$tmp/prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$tmp/configure.log" || { cat "$tmp/configure.log"; exit 1; }
cmake --build "$tmp/consumer" > "$tmp/build.log" || { cat "$tmp/build.log"; exit 1; }
out=$("$tmp/consumer/consumer" "$tmp/prefix/share/collinear/configs/room_rig.yaml")
echo "consumer printed: $out"
[ "$out" = "4 ok Mono8" ]
