# The image of every flexarm-ilc process (deploy/docker-compose.yml runs one container each).
#
#   docker build -f deploy/Dockerfile -t flexarm-ilc:latest .      (from the repository root)
#   podman build --network host -v "$PWD/build/ccache:/ccache" -f deploy/Dockerfile \
#     -t flexarm-ilc:latest .       (reuses the compile work of the host's tools/lab build)
#
# Stage "build": Debian bookworm with the packages the image's build needs (tools/lab deps
# --image: the list IMAGE_BUILD_PACKAGES of tools/lab, a subset of the project's PACKAGES),
# then a Release build of the service binaries and flexarm-monitor only (no tests, no
# benchmarks, none of the host tools), through ccache: with /ccache a volume of the host's
# BUILD_DIR/ccache (podman build -v), the files the host compiled are not compiled again
# (base_dir, the source root here /opt/flexarm and in tools/lab the checkout, makes the two
# roots hit the same entries). Stage "runtime":
# bookworm-slim with only the shared libraries the binaries load, fast-discovery-server
# (fastdds-tools), the binaries, the experiment configuration, the QoS profiles and the
# bridge's web root and uPlot files; the services run as the user flexarm (uid 10001, gid
# 10001): give it the results folder (chown 10001:10001).
FROM debian:bookworm AS build
WORKDIR /opt/flexarm
COPY tools/lab tools/lab
# tools/lab deps also installs the npm packages of tools/npm (npm ci into build/npm): the
# bridge's page loads uPlot from there.
COPY tools/npm tools/npm
# A network whose TLS goes through a proxy with its own CA: give the build that CA bundle,
# e.g. podman build -v /etc/ssl/certs/ca-certificates.crt:/run/host-ca.crt:ro
# --build-arg CURL_CA_BUNDLE=/run/host-ca.crt (only the uPlot download uses TLS).
ARG CURL_CA_BUNDLE=
# (podman build -v DIR:/var/cache/apt/archives: packages already downloaded, kept for the
# next build; without that volume no package file stays in a layer)
RUN tools/lab deps --image && rm -rf /var/lib/apt/lists/* \
 && { mountpoint -q /var/cache/apt/archives || apt-get clean; }
COPY CMakeLists.txt ./
COPY idl idl
COPY common common
COPY services services
COPY tools tools
COPY deploy deploy
ENV CCACHE_DIR=/ccache CCACHE_BASEDIR=/opt/flexarm CCACHE_NOHASHDIR=1 CCACHE_SLOPPINESS=locale
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DFLEXARM_BUILD_TESTS=OFF -DFLEXARM_BUILD_BENCHMARKS=OFF \
      -DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache \
 && cmake --build build --target flexarm-plant flexarm-controller flexarm-estimator \
      flexarm-learner flexarm-recorder flexarm-supervisor flexarm-bridge flexarm-monitor \
 && mkdir -p /opt/flexarm/image-bin \
 && for b in plant controller estimator learner recorder supervisor bridge monitor; do \
      strip -o /opt/flexarm/image-bin/flexarm-$b build/bin/flexarm-$b; done

FROM debian:bookworm-slim AS runtime
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libspdlog1.10 libyaml-cpp0.7 libsqlite3-0 libfftw3-double3 \
      libzstd1 liblz4-1 fastdds-tools \
 && { mountpoint -q /var/cache/apt/archives || apt-get clean; } \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /usr/share/doc /usr/share/man \
 && groupadd --system --gid 10001 flexarm \
 && useradd --system --uid 10001 --gid 10001 --home-dir /var/lib/flexarm --create-home \
      --shell /usr/sbin/nologin flexarm
COPY --from=build /opt/flexarm/image-bin/ /usr/local/bin/
# The binaries look for their defaults under the source tree they were built from.
COPY deploy/config /opt/flexarm/deploy/config
COPY deploy/profiles /opt/flexarm/deploy/profiles
# flexarm-bridge's web root and the uPlot files it serves under /vendor/ (its defaults).
COPY services/bridge/web /opt/flexarm/services/bridge/web
COPY --from=build /opt/flexarm/build/npm/node_modules/uplot/dist /opt/flexarm/build/npm/node_modules/uplot/dist
ENV FASTRTPS_DEFAULT_PROFILES_FILE=/opt/flexarm/deploy/profiles/flexarm.xml
USER flexarm
WORKDIR /var/lib/flexarm
CMD ["flexarm-monitor", "--help"]
