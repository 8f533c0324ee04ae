# SATI under docker compose: the C++ core and the Python app (simulation and browser GUI).
#
#   docker compose up --build                         # from the repository root (../compose.yaml)
#   docker compose -f docker/compose.yaml up --build  # the same, naming this file
#
# Then open the URL the app prints (`docker compose logs app`), http://127.0.0.1:7000/?token=...
# Only the GUI's port 7000 is published, on 127.0.0.1 unless SATI_PUBLISH_ADDRESS says otherwise
# (and as host port SATI_PUBLISH_PORT, default 7000).
# The core's port 5757 stays on the internal network "core", which only the two services share.
# Both images run as the non-root user sati (uid 10001) and define their health checks.
# See docs/docker.md.
name: sati

# What both builds take from your shell: the proxy variables (only those that are set are
# passed), the compile jobs and the optional CA bundle for a TLS-intercepting proxy
# (SATI_EXTRA_CA=/etc/ssl/certs/ca-certificates.crt; see docs/docker.md).
x-build-inputs: &build-inputs
  args:
    - HTTP_PROXY
    - HTTPS_PROXY
    - NO_PROXY
    - http_proxy
    - https_proxy
    - no_proxy
    - JOBS=${SATI_BUILD_JOBS:-}
    - DEBIAN_IMAGE=${SATI_DEBIAN_IMAGE:-debian:bookworm-slim}
  secrets: [extra_ca]

services:
  core:
    build:
      context: ..
      dockerfile: docker/core.Dockerfile
      <<: *build-inputs
    image: sati-core:${SATI_IMAGE_TAG:-latest}
    command: ["--endpoint", "tcp://0.0.0.0:5757", "--allow-remote"]
    expose: ["5757"]
    networks: [core]
    volumes:
      - core-cache:/home/sati/.cache   # the collision-matrix cache of op load_robot
    read_only: true
    tmpfs: [/tmp]
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: unless-stopped

  app:
    build:
      context: ..
      dockerfile: docker/app.Dockerfile
      <<: *build-inputs
    image: sati-app:${SATI_IMAGE_TAG:-latest}
    command: ["run", "--host", "0.0.0.0", "--port", "7000", "--no-browser", "--core", "tcp://core:5757"]
    environment:
      # The GUI's access token, passed through from your shell when set; when unset the GUI
      # makes one up and prints it in the URL.
      - SATI_TOKEN
    ports:
      - "${SATI_PUBLISH_ADDRESS:-127.0.0.1}:${SATI_PUBLISH_PORT:-7000}:7000"
    networks: [core, default]
    depends_on:
      core:
        condition: service_healthy
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: unless-stopped

networks:
  core:
    internal: true   # no route out: the core talks to the app only

volumes:
  core-cache:

secrets:
  extra_ca:
    file: ${SATI_EXTRA_CA:-/dev/null}   # empty: the builds trust only their own CA store
