#!/bin/sh
# Runs a build command (apt-get, pip) trusting the optional build secret `extra_ca`: a PEM
# bundle of CA certificates, for networks whose proxy intercepts TLS. Mount it with
#   RUN --mount=type=secret,id=extra_ca docker/with-build-ca.sh CMD...
# Without the secret (or with an empty one) CMD runs unchanged. The bundle replaces the default
# trust of apt's https and of pip for this command only: pass a complete bundle (the host's
# /etc/ssl/certs/ca-certificates.crt when the proxy's CA is installed there). See docs/docker.md.
set -eu
ca=/run/secrets/extra_ca
if [ ! -s "$ca" ]; then
  exec "$@"
fi
conf=$(mktemp)
printf 'Acquire::https::CAInfo "%s";\n' "$ca" > "$conf"
export APT_CONFIG="$conf" PIP_CERT="$ca" REQUESTS_CA_BUNDLE="$ca" SSL_CERT_FILE="$ca"
status=0
"$@" || status=$?
rm -f "$conf"
exit "$status"
