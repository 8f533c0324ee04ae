#!/usr/bin/env bash
# Health check of the core container: succeeds when a ZeroMQ peer answers on the core's port
# with a ZMTP 3 greeting. sati-core binds its socket only after it has loaded the protocol schema
# and built its op table, so an answer means the core is serving. (The core image has no SATI
# client to send a real `ping`; this needs only bash and coreutils.)
# Usage: core-healthcheck.sh [PORT [HOST]]   (defaults 5757 127.0.0.1)
set -euo pipefail
port="${1:-5757}"
host="${2:-127.0.0.1}"
if ! exec 3<>"/dev/tcp/$host/$port"; then
  echo "sati-core: nothing listens on $host:$port" >&2
  exit 1
fi
# Our ZMTP signature (0xFF, 8 bytes padding, 0x7F) and major version 3: the peer answers with its
# own signature and version.
printf '\xff\x00\x00\x00\x00\x00\x00\x00\x01\x7f\x03' >&3
greeting=$(timeout 3 head -c 11 <&3 | od -An -tx1 | tr -d ' \n' || true)
exec 3<&-
if [[ ${#greeting} -ne 22 || ${greeting:0:2} != ff || ${greeting:18:4} != 7f03 ]]; then
  echo "sati-core: no ZMTP 3 greeting from $host:$port (got '${greeting}')" >&2
  exit 1
fi
echo "sati-core answers ZeroMQ on $host:$port"
