#!/usr/bin/env bash
# Builds empty stand-in .deb packages for the core's build stage and prints their paths, one a
# line, for scripts/install_apt.sh (apt installs a local .deb given by path and resolves its
# Depends). libpcl-dev depends on development packages sati-core never builds against — VTK's
# and VTK-Qt's (with a JDK, MPI, HDF5, GDAL, Qt, ...) and every Boost library — which are about
# half the build stage's packages and time. PCL's CMake config treats VTK as optional, so an
# empty libvtk9-dev is enough; an empty libboost-all-dev depends on the Boost libraries PCL's
# and OMPL's CMake configs do look for.
# Usage: stub-packages.sh OUTDIR NAME[=DEP,DEP...]...
set -euo pipefail
out="$1"
shift
mkdir -p "$out"
for spec in "$@"; do
  name="${spec%%=*}"
  depends=""
  [[ "$spec" != *=* ]] || depends="Depends: ${spec#*=}"$'\n'
  root="$out/$name"
  mkdir -p "$root/DEBIAN"
  # Epoch 99: newer than the archive's version, so apt keeps the stand-in.
  printf 'Package: %s\nVersion: 99:0-sati\nArchitecture: all\nMaintainer: SATI core build stage <sati@localhost>\n%sDescription: empty stand-in in the sati-core build stage\n' \
    "$name" "${depends//,/, }" > "$root/DEBIAN/control"
  dpkg-deb --build --root-owner-group "$root" "$out/$name.deb" >/dev/null
  rm -rf "$root"
  echo "$out/$name.deb"
done
