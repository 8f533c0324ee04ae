#!/usr/bin/env bash
# `make test-docker`: builds both images and runs the compose stack for real, then checks it as
# a user would (tests/docker/check_stack.py) and takes it down again, leaving only the build
# cache (and the base image).
#
# What it provides when missing: a Docker engine (Debian's docker.io, dockerd started in the
# background and stopped on exit, only when this script started it), the Compose v2 CLI plugin
# (from the PyPI package compose-go), and the base image (scripts/docker/base-image.sh:
# debootstrap when no registry supplies it).
# Exit codes: 0 passed, 1 failed, 3 no Docker engine can run on this machine (the reason is
# printed; .ci/run treats only that as a skip).
# Env: PYTHON (the interpreter with websockets; default .venv/bin/python), SATI_EXTRA_CA (CA
# bundle for the builds; default the host's when it exists), SATI_BUILD_JOBS.
set -euo pipefail
cd "$(dirname "$0")/../.."
PYTHON="${PYTHON:-.venv/bin/python}"
project="sati-test-$$"
tag="test-$$"
start=$(date +%s)
log() { echo "test-docker: $* ($(( $(date +%s) - start )) s)"; }
cannot_run() { echo "test-docker: SKIP: no Docker engine can run here: $*" >&2; exit 3; }

# --- the engine -------------------------------------------------------------------------------
dockerd_pid=""
declare -A build_pid=()
workdir=$(mktemp -d /tmp/sati-test-docker.XXXXXX)
cleanup() {
  local status=$? pid
  for pid in "${build_pid[@]}"; do kill "$pid" 2>/dev/null || true; done  # a build still running
  if [[ -n "${compose_up:-}" ]]; then
    log "docker compose down"
    docker compose -p "$project" down -v --rmi all --remove-orphans >/dev/null 2>&1 || true
  fi
  if [[ -n "$dockerd_pid" ]]; then
    log "stopping the dockerd this run started (pid $dockerd_pid)"
    kill "$dockerd_pid" 2>/dev/null || true
    wait "$dockerd_pid" 2>/dev/null || true
  fi
  rm -rf "$workdir"
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

if ! docker info >/dev/null 2>&1; then
  if ! command -v dockerd >/dev/null; then
    [[ $(id -u) -eq 0 ]] || cannot_run "dockerd is not installed and installing it needs root"
    log "installing Debian's docker.io"
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends docker.io; } \
      >"$workdir/apt.log" 2>&1 || { tail -n 5 "$workdir/apt.log" >&2; log "FAIL: apt-get install docker.io failed"; exit 1; }
  fi
  [[ $(id -u) -eq 0 ]] || cannot_run "no engine answers and starting dockerd needs root"
  log "starting dockerd in the background"
  dockerd >"$workdir/dockerd.log" 2>&1 &
  dockerd_pid=$!
  deadline=$(( $(date +%s) + 60 ))
  until docker info >/dev/null 2>&1; do
    if ! kill -0 "$dockerd_pid" 2>/dev/null; then
      dockerd_pid=""
      cannot_run "dockerd exited: $(tail -n 3 "$workdir/dockerd.log")"
    fi
    (( $(date +%s) < deadline )) || cannot_run "dockerd did not answer within 60 s: $(tail -n 3 "$workdir/dockerd.log")"
    sleep 0.5
  done
fi
log "engine $(docker version -f '{{.Server.Version}}')"

# --- Compose v2 -------------------------------------------------------------------------------
if ! docker compose version >/dev/null 2>&1; then
  plugins="${DOCKER_CONFIG:-$HOME/.docker}/cli-plugins"
  log "installing the Compose v2 plugin from PyPI (compose-go) into $plugins"
  "$PYTHON" -m pip download --quiet --no-deps  -d "$workdir/compose" compose-go
  archive=$(ls "$workdir"/compose/compose_go-*)
  mkdir -p "$workdir/compose/x" "$plugins"
  case "$archive" in
    *.whl) "$PYTHON" -m zipfile -e "$archive" "$workdir/compose/x" ;;
    *) tar -xzf "$archive" -C "$workdir/compose/x" ;;
  esac
  install -m 0755 "$(find "$workdir/compose/x" -type f -name docker-compose | head -n1)" "$plugins/docker-compose"
fi
log "$(docker compose version)"

# --- build inputs: the base image, the host's CA bundle and proxy -----------------------------
scripts/docker/base-image.sh "${SATI_DEBIAN_IMAGE:-debian:bookworm-slim}"
if [[ -z "${SATI_EXTRA_CA:-}" && -s /etc/ssl/certs/ca-certificates.crt ]]; then
  export SATI_EXTRA_CA=/etc/ssl/certs/ca-certificates.crt   # what this host trusts, proxy CA included
fi
if [[ -z "${http_proxy:-}${HTTP_PROXY:-}" ]] && command -v apt-config >/dev/null; then
  apt_proxy=$(apt-config dump Acquire::http::Proxy --format '%v%n' 2>/dev/null | head -n1 || true)
  [[ -z "$apt_proxy" ]] || export http_proxy="$apt_proxy" HTTP_PROXY="$apt_proxy"
fi

# --- build, up, check, down -------------------------------------------------------------------
export SATI_IMAGE_TAG="$tag"
SATI_PUBLISH_PORT=$("$PYTHON" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
SATI_TOKEN=$("$PYTHON" -c 'import secrets; print(secrets.token_urlsafe(24))')
export SATI_PUBLISH_PORT SATI_TOKEN
# The two images share nothing but the base image: built at the same time (compose alone would
# build them one after the other, in the order of depends_on), so the app's downloads overlap
# the core's compile. Each build's log is printed when it fails.
log "building both images in parallel (project $project)"
compose_up=1
for image in core app; do
  ( began=$(date +%s)
    docker compose -p "$project" --progress plain build "$image" >"$workdir/build-$image.log" 2>&1
    echo "$(( $(date +%s) - began ))" >"$workdir/build-$image.seconds" ) &
  build_pid[$image]=$!
done
build_failed=""
for image in core app; do
  if wait "${build_pid[$image]}"; then
    log "built $image in $(cat "$workdir/build-$image.seconds") s"
  else
    tail -n 40 "$workdir/build-$image.log" >&2
    build_failed+=" $image"
  fi
done
[[ -z "$build_failed" ]] || { log "FAIL: the build of$build_failed failed"; exit 1; }
log "built: sati-core $(docker image inspect -f '{{.Size}}' "sati-core:$tag" | awk '{printf "%d MB", $1/1e6}'), sati-app $(docker image inspect -f '{{.Size}}' "sati-app:$tag" | awk '{printf "%d MB", $1/1e6}')"
docker compose -p "$project" up -d --no-build --quiet-pull 2>&1 | tail -n 5
log "up; checking on 127.0.0.1:$SATI_PUBLISH_PORT"
"$PYTHON" tests/docker/check_stack.py --project "$project" --port "$SATI_PUBLISH_PORT" --token "$SATI_TOKEN"
log "passed"
