# The SATI core image: sati-core built on Debian 12 against Debian's PCL, OMPL and FCL, serving
# the protocol on TCP inside the compose network. The build context is the repository root:
#   docker build -f docker/core.Dockerfile -t sati-core .
# (docker compose does this; see docs/docker.md. BuildKit is required: RUN --mount.)
# Optional build inputs: the secret `extra_ca` (a CA bundle for a TLS-intercepting proxy, see
# docker/with-build-ca.sh), the proxy variables (HTTP_PROXY, ... are predefined build args),
# JOBS (parallel compile jobs, default nproc) and DEBIAN_IMAGE (the base image).

ARG DEBIAN_IMAGE=debian:bookworm-slim

# --- build: the C++ toolchain and -dev packages, then the sati-core target only ------------
FROM ${DEBIAN_IMAGE} AS build
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
# Packages of scripts/apt-packages.txt that building sati-core alone does not use: the Python
# venv, the browser the Python tests drive, GoogleTest and git. Everything else in that list is
# installed, by the same script `make setup` uses, so the list exists once.
ARG SATI_APT_NOT_FOR_CORE="python3-venv python3-dev chromium libgtest-dev git"
# Development packages libpcl-dev depends on that sati-core never builds against: installed as
# empty stand-ins (docker/stub-packages.sh), which halves this stage's packages. VTK is optional
# to PCL's CMake config; of Boost, PCL's and OMPL's configs look for the libraries named here.
ARG SATI_APT_STUBS="libvtk9-dev libvtk9-qt-dev \
libboost-all-dev=libboost-dev,libboost-system-dev,libboost-filesystem-dev,libboost-date-time-dev,libboost-iostreams-dev,libboost-serialization-dev"
# dpkg need not fsync each file it unpacks in a build stage, which is thrown away when the
# build fails anyway (the runtime stage keeps dpkg's default). A package that registers man
# pages with update-alternatives fails where a slim image has no /usr/share/man/man1.
RUN echo force-unsafe-io > /etc/dpkg/dpkg.cfg.d/sati-build-stage && mkdir -p /usr/share/man/man1
COPY scripts/apt-packages.txt scripts/install_apt.sh docker/with-build-ca.sh docker/stub-packages.sh /tmp/sati/
RUN sed -e 's/#.*//' -e 's/[[:space:]]//g' /tmp/sati/apt-packages.txt | grep -v '^$' \
      | grep -vxF -f <(tr ' ' '\n' <<<"$SATI_APT_NOT_FOR_CORE") > /tmp/sati/core-build-packages.txt
RUN /tmp/sati/stub-packages.sh /tmp/sati/stubs $SATI_APT_STUBS >> /tmp/sati/core-build-packages.txt
RUN --mount=type=secret,id=extra_ca \
    /tmp/sati/with-build-ca.sh /tmp/sati/install_apt.sh /tmp/sati/core-build-packages.txt \
 && rm -rf /var/lib/apt/lists/* /tmp/sati/stubs

WORKDIR /src
COPY CMakeLists.txt ./
COPY cpp cpp
# The protocol schema is embedded into the binary at build time.
COPY python/sati/protocol python/sati/protocol
# --as-needed drops the PCL libraries sati-core names but never calls (io, which links VTK).
# cpp/CMakeLists.txt compiles the one source that uses pcl/surface (ConvexHull) with
# PCL_NO_PRECOMPILE, so that ConvexHull is compiled into sati-core instead of being taken from
# libpcl_surface, which links VTK too. The runtime stage then needs no VTK.
ARG JOBS=
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSATI_BUILD_TESTS=OFF \
      -DCMAKE_EXE_LINKER_FLAGS=-Wl,--as-needed \
 && cmake --build build --target sati-core -j"${JOBS:-$(nproc)}" \
 && strip --strip-unneeded build/cpp/sati-core
COPY docker/runtime-packages.sh /tmp/sati/
RUN /tmp/sati/runtime-packages.sh build/cpp/sati-core > /tmp/sati/runtime-packages.txt \
 && cat /tmp/sati/runtime-packages.txt \
 && if grep -E '^lib(vtk|gl|llvm|qt)' /tmp/sati/runtime-packages.txt; then \
      echo "sati-core links a library it must not ship" >&2; exit 1; fi

# --- runtime: the shared libraries sati-core loads, nothing else ----------------------------
FROM ${DEBIAN_IMAGE} AS runtime
ARG DEBIAN_FRONTEND=noninteractive
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
COPY --from=build /tmp/sati/runtime-packages.txt /tmp/sati/with-build-ca.sh /tmp/
RUN --mount=type=secret,id=extra_ca \
    /tmp/with-build-ca.sh apt-get update -qq \
 && xargs -a /tmp/runtime-packages.txt /tmp/with-build-ca.sh \
      apt-get install -y -qq --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/log/apt /var/log/dpkg.log \
      /tmp/runtime-packages.txt /tmp/with-build-ca.sh
# A regular (non-system) user and group with the same id, 10001, so that files it writes on a
# mounted volume have a stable owner; its cache directory is its own (the core-cache volume).
RUN groupadd --gid 10001 sati \
 && useradd --uid 10001 --gid sati --no-log-init --create-home --home-dir /home/sati \
      --shell /usr/sbin/nologin sati \
 && install -d -o sati -g sati -m 0755 /home/sati/.cache /home/sati/.cache/sati
COPY --from=build /src/build/cpp/sati-core /usr/local/bin/sati-core
COPY docker/core-healthcheck.sh /usr/local/bin/sati-core-healthcheck
# Op load_robot reads the URDF, SRDF and meshes by path: the robot files sit at the path they
# have in the app image (/opt/sati/python/sati/robots), so the paths the app sends resolve here.
COPY python/sati/robots /opt/sati/python/sati/robots
RUN ! ldd /usr/local/bin/sati-core | grep 'not found' && sati-core --version && sati-core --list-ops

USER sati
WORKDIR /home/sati
EXPOSE 5757
HEALTHCHECK --interval=10s --timeout=5s --start-period=10s --retries=3 \
  CMD ["sati-core-healthcheck", "5757"]
ENTRYPOINT ["sati-core"]
# The core has no authentication: --allow-remote is needed to bind 0.0.0.0, and compose keeps
# the port on an internal network that only the app shares.
CMD ["--endpoint", "tcp://0.0.0.0:5757", "--allow-remote"]
