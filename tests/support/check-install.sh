#!/usr/bin/env bash
# Installs the build tree into a scratch prefix and builds examples/standalone against it with
# find_package(slamadapt), as a user's project would; then runs the version check.
#   usage: check-install.sh SOURCE_DIR BINARY_DIR
set -euo pipefail
src=$1
bin=$2
prefix=$bin/test-scratch/install-prefix
rm -rf "$prefix" "$bin/test-scratch/standalone"
cmake --install "$bin" --prefix "$prefix" >/dev/null
cmake -S "$src/examples/standalone" -B "$bin/test-scratch/standalone" -G Ninja \
      -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$bin/test-scratch/standalone" -j 2 >/dev/null
"$bin/test-scratch/standalone/check_versions"
test -x "$prefix/bin/slamadapt"
"$prefix/bin/slamadapt" --help >/dev/null
echo "check-install: find_package(slamadapt) from $prefix works"
