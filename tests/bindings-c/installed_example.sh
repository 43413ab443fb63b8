#!/usr/bin/env bash
# installed_example.sh BUILD_DIR WORK_DIR EXAMPLE_SOURCE DATASET: installs the build into
# WORK_DIR/prefix, builds the C example against it (CMake package and pkg-config), runs it.
set -euo pipefail
build_dir=$1 work=$2 example=$3 dataset=$4
rm -rf "$work"
cmake --install "$build_dir" --prefix "$work/prefix" > "$work.install.log"
cmake -S "$(dirname "$0")/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
      -DEXAMPLE_SOURCE="$example" > /dev/null
cmake --build "$work/consumer" > /dev/null
# pkg-config: the header compiles and the library links from the .pc file alone.
PKG_CONFIG_PATH="$work/prefix/lib/pkgconfig" pkg-config --exists sonarmap
printf '#include <sonarmap/sonarmap.h>\nint main(void) { return sonarmap_version()[0] == 0; }\n' \
    > "$work/version.c"
cc -std=c99 -Wall -Wextra -pedantic -Werror "$work/version.c" -o "$work/version" \
    $(PKG_CONFIG_PATH="$work/prefix/lib/pkgconfig" pkg-config --cflags --libs sonarmap) \
    -Wl,-rpath,"$work/prefix/lib"
"$work/version"
"$work/consumer/stream_dataset" "$dataset" "$work/out" 0.2
test -s "$work/out/mesh.stl"
