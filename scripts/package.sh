#!/usr/bin/env bash
# Builds the Debian package from the tree: installs what is missing (scripts/setup.sh), builds
# what the package holds (programs, man pages; target startrack_package_contents) into
# BUILD_DIR (default build/, the tree scripts/test.sh uses: in CI nothing is rebuilt), and
# packs it with CPack's DEB generator (why CPack: cmake/Packaging.cmake). Prints the path of
# the .deb (BUILD_DIR/package/startrack_VERSION_ARCH.deb). Extra arguments go to cmake.
# Install it: apt-get install ./build/package/startrack_*.deb (or dpkg -i, with its Depends:
# installed); deploy/README.md.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh" >&2
build_dir="${BUILD_DIR:-$root/build}"
BUILD_DIR="$build_dir" BUILD_TARGET=startrack_package_contents "$root/scripts/build.sh" "$@" >&2
rm -f "$build_dir"/package/startrack_*.deb
(cd "$build_dir" && cpack -G DEB --config CPackConfig.cmake >&2)
ls "$build_dir"/package/startrack_*.deb
