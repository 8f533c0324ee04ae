#!/usr/bin/env bash
# Makes the Debian 12 base image the Dockerfiles build FROM, without a container registry:
# `debootstrap --variant=minbase bookworm` from the Debian archive apt already uses on this
# machine, then `docker import`. Skips when the image exists (an earlier run) or a registry
# supplies it (`docker pull`).
# Usage: base-image.sh [TAG]   (default debian:bookworm-slim; env DEBIAN_MIRROR overrides the
# archive URL, otherwise it is read from /etc/apt/sources.list*)
set -euo pipefail
tag="${1:-debian:bookworm-slim}"
if docker image inspect "$tag" >/dev/null 2>&1; then
  echo "base image: $tag exists"
  exit 0
fi
if timeout 120 docker pull -q "$tag" >/dev/null 2>&1; then
  echo "base image: $tag pulled from a registry"
  exit 0
fi
echo "base image: no registry supplies $tag; building it from the Debian archive"
if [[ -z "${DEBIAN_MIRROR:-}" ]]; then
  # The first archive that serves bookworm, from deb822 (.sources) or one-line (.list) files.
  DEBIAN_MIRROR=$(cat /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources 2>/dev/null \
    | awk '/^URIs:/ { print $2 } /^deb / { for (i = 2; i <= NF; i++) if ($i ~ /^[a-z]+:\/\//) { print $i; break } }' \
    | grep -E '/debian/?$' | head -n1 || true)
  DEBIAN_MIRROR="${DEBIAN_MIRROR:-http://deb.debian.org/debian}"
fi
command -v debootstrap >/dev/null || { apt-get update -qq && apt-get install -y -qq --no-install-recommends debootstrap; }
root=$(mktemp -d /tmp/sati-base.XXXXXX)
trap 'rm -rf "$root"' EXIT
echo "base image: debootstrap --variant=minbase bookworm from $DEBIAN_MIRROR"
start=$(date +%s)
debootstrap --variant=minbase --components=main bookworm "$root" "$DEBIAN_MIRROR" >"$root.log" 2>&1 \
  || { tail -n 20 "$root.log" >&2; rm -f "$root.log"; exit 1; }
rm -f "$root.log"
# Slim, as the registry's image is: no apt lists, caches, docs or man pages; apt keeps no .debs.
rm -rf "$root"/var/lib/apt/lists/* "$root"/var/cache/apt/*.bin "$root"/var/cache/apt/archives/*.deb \
  "$root"/usr/share/doc/* "$root"/usr/share/man/* "$root"/usr/share/info/* "$root"/var/log/*.log
# The suites a bookworm image gets from the registry: the release, its updates and security.
security="${DEBIAN_SECURITY_MIRROR:-${DEBIAN_MIRROR%/debian*}/debian-security}"
printf 'deb %s bookworm main\ndeb %s bookworm-updates main\ndeb %s bookworm-security main\n' \
  "$DEBIAN_MIRROR" "$DEBIAN_MIRROR" "$security" > "$root/etc/apt/sources.list"
cat > "$root/etc/apt/apt.conf.d/docker-clean" <<'CONF'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache ""; Dir::Cache::srcpkgcache "";
CONF
printf 'path-exclude /usr/share/doc/*\npath-include /usr/share/doc/*/copyright\npath-exclude /usr/share/man/*\npath-exclude /usr/share/info/*\npath-exclude /usr/share/locale/*\n' \
  > "$root/etc/dpkg/dpkg.cfg.d/docker-slim"
printf 'APT::Install-Recommends "false";\nAPT::Install-Suggests "false";\n' > "$root/etc/apt/apt.conf.d/docker-no-recommends"
tar -C "$root" --numeric-owner -c . | docker import --change 'CMD ["bash"]' - "$tag" >/dev/null
echo "base image: $tag imported in $(( $(date +%s) - start )) s ($(docker image inspect -f '{{.Size}}' "$tag" | awk '{printf "%d MB", $1/1e6}'))"
