# The SATI app image: the Python package (simulation, engine, browser GUI) in a virtualenv on
# Debian 12. It does not build or run the C++ core: it connects to the core service with
# `sati run --core tcp://core:5757` (Core.connect). The build context is the repository root:
#   docker build -f docker/app.Dockerfile -t sati-app .
# (BuildKit is required: RUN --mount.) Optional build inputs: the secret `extra_ca` (a CA
# bundle for a TLS-intercepting proxy, see docker/with-build-ca.sh), the proxy variables
# (HTTP_PROXY, ... are predefined build args) and DEBIAN_IMAGE (the base image).

ARG DEBIAN_IMAGE=debian:bookworm-slim

# --- build: the virtualenv. build-essential and python3-dev are there for platforms without
# binary wheels (pybullet has none for arm64); on amd64 pip only downloads wheels. -------------
FROM ${DEBIAN_IMAGE} AS build
ARG DEBIAN_FRONTEND=noninteractive
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
# dpkg need not fsync each file it unpacks in a build stage, which is thrown away when the
# build fails anyway (the runtime stage keeps dpkg's default).
RUN echo force-unsafe-io > /etc/dpkg/dpkg.cfg.d/sati-build-stage
COPY docker/with-build-ca.sh /tmp/sati/
RUN --mount=type=secret,id=extra_ca \
    /tmp/sati/with-build-ca.sh apt-get update -qq \
 && /tmp/sati/with-build-ca.sh apt-get install -y -qq --no-install-recommends \
      build-essential python3-dev python3-venv \
 && rm -rf /var/lib/apt/lists/*
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
WORKDIR /opt/sati
RUN python3 -m venv /opt/sati/venv
# The dependencies first, read from pyproject.toml, so that a source change reuses this layer.
COPY pyproject.toml README.md ./
RUN python3 -c 'import tomllib; print("\n".join(tomllib.load(open("pyproject.toml", "rb"))["project"]["dependencies"]))' \
      > /tmp/requirements.txt
RUN --mount=type=secret,id=extra_ca \
    /tmp/sati/with-build-ca.sh /opt/sati/venv/bin/pip install -q -r /tmp/requirements.txt
# Lean: what sati never loads goes (pybullet's example data, gym environments and EGL plug-in;
# the robot files are SATI's own), and debug sections are stripped from the wheels' shared
# objects that carry them (pybullet's; the others are left as built: auditwheel's patched
# libraries break when stripped).
RUN site=$(/opt/sati/venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])') \
 && rm -rf "$site"/pybullet_data "$site"/pybullet_envs "$site"/pybullet_examples "$site"/pybullet_robots \
      "$site"/eglRenderer*.so \
 && find "$site" -name '*.so*' -type f | while read -r so; do \
      if [[ $(readelf -S "$so") == *.debug_info* ]]; then strip --strip-debug "$so"; fi; done \
 && /opt/sati/venv/bin/python -c 'import pybullet, numpy, zmq, meshcat, websockets, msgpack'
COPY python python
# Editable, so the package stays at /opt/sati/python/sati: the core image holds the robot files
# at that same path, because op load_robot takes the URDF's path and the core reads it itself.
# (pip fetches the build backend, setuptools, from the index: through the CA wrapper too.)
RUN --mount=type=secret,id=extra_ca \
    /tmp/sati/with-build-ca.sh /opt/sati/venv/bin/pip install -q --no-deps -e /opt/sati \
 && /opt/sati/venv/bin/python -c 'import sati.cli.main'

# --- runtime: python3 and the virtualenv ----------------------------------------------------
FROM ${DEBIAN_IMAGE} AS runtime
ARG DEBIAN_FRONTEND=noninteractive
COPY docker/with-build-ca.sh /tmp/
RUN --mount=type=secret,id=extra_ca \
    /tmp/with-build-ca.sh apt-get update -qq \
 && /tmp/with-build-ca.sh apt-get install -y -qq --no-install-recommends python3-venv \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/log/apt /var/log/dpkg.log /tmp/with-build-ca.sh
# A regular (non-system) user and group with the same id, 10001; its home and cache are its own.
RUN groupadd --gid 10001 sati \
 && useradd --uid 10001 --gid sati --no-log-init --create-home --home-dir /home/sati \
      --shell /usr/sbin/nologin sati \
 && install -d -o sati -g sati -m 0755 /home/sati/.cache
COPY --from=build /opt/sati /opt/sati
COPY docker/app-healthcheck.py /usr/local/bin/sati-app-healthcheck
ENV PATH=/opt/sati/venv/bin:$PATH PYTHONUNBUFFERED=1 PYTHONDONTWRITEBYTECODE=1
RUN sati --version

USER sati
WORKDIR /home/sati
EXPOSE 7000
HEALTHCHECK --interval=10s --timeout=10s --start-period=90s --retries=3 \
  CMD ["python3", "/usr/local/bin/sati-app-healthcheck", "7000"]
ENTRYPOINT ["sati"]
# Binding 0.0.0.0 makes the GUI require an access token: SATI_TOKEN when set, else one it makes
# up and prints in the URL (`docker compose logs app`).
CMD ["run", "--host", "0.0.0.0", "--port", "7000", "--no-browser", "--core", "tcp://core:5757"]
