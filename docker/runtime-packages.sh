#!/usr/bin/env bash
# Prints, one per line, the Debian packages that own the shared libraries a binary loads
# (ldd's transitive list). The core image's build stage runs it on sati-core so that the runtime
# stage installs exactly those packages and none of the -dev packages.
# Usage: runtime-packages.sh BINARY
set -euo pipefail
binary="$1"
if ldd "$binary" | grep -q 'not found'; then
  ldd "$binary" | grep 'not found' >&2
  echo "runtime-packages: $binary has unresolved libraries" >&2
  exit 1
fi
owner() {  # the package owning a library path; Debian 12 merged /usr, dpkg knows one spelling
  local path="$1" real candidate
  real=$(realpath "$path")
  for candidate in "$path" "$real" "/usr$path" "/usr$real" "${path#/usr}" "${real#/usr}"; do
    if dpkg-query -S "$candidate" 2>/dev/null | head -n1; then return 0; fi
  done
  echo "runtime-packages: no Debian package owns $path" >&2
  exit 1  # runs in the pipeline's subshell: pipefail fails the script
}
ldd "$binary" | awk '$2 == "=>" && $3 ~ /^\// { print $3 }' | sort -u | while read -r lib; do
  owner "$lib"
done | cut -d: -f1 | sort -u
