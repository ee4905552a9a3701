# The image of every flexarm-ilc process (deploy/docker-compose.yml runs one container each).
#
#   docker build -f deploy/Dockerfile -t flexarm-ilc:latest .      (from the repository root)
#
# Stage "build": Debian bookworm with the project's own Debian packages (tools/lab deps reads
# the PACKAGES list, so the image builds with exactly what the project declares), then a
# Release build without tests and benchmarks. Stage "runtime": bookworm-slim with only the
# shared libraries the binaries load, fast-discovery-server (fastdds-tools), the binaries, the
# experiment configuration, the QoS profiles, and the bridge's web root and uPlot files.
FROM debian:bookworm AS build
WORKDIR /opt/flexarm
COPY tools/lab tools/lab
# tools/lab deps also installs the npm packages of tools/npm (npm ci into build/npm): the
# bridge's page loads uPlot from there.
COPY tools/npm tools/npm
RUN tools/lab deps && rm -rf /var/lib/apt/lists/*
COPY CMakeLists.txt ./
COPY idl idl
COPY common common
COPY services services
COPY tools tools
COPY deploy deploy
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DFLEXARM_BUILD_TESTS=OFF -DFLEXARM_BUILD_BENCHMARKS=OFF \
 && cmake --build build \
 && strip build/bin/flexarm-*

FROM debian:bookworm-slim AS runtime
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libspdlog1.10 libyaml-cpp0.7 libsqlite3-0 libfftw3-double3 \
      libzstd1 liblz4-1 fastdds-tools \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/flexarm/build/bin/ /usr/local/bin/
# The binaries look for their defaults under the source tree they were built from.
COPY deploy/config /opt/flexarm/deploy/config
COPY deploy/profiles /opt/flexarm/deploy/profiles
# flexarm-bridge's web root and the uPlot files it serves under /vendor/ (its defaults).
COPY services/bridge/web /opt/flexarm/services/bridge/web
COPY --from=build /opt/flexarm/build/npm/node_modules/uplot/dist /opt/flexarm/build/npm/node_modules/uplot/dist
ENV FASTRTPS_DEFAULT_PROFILES_FILE=/opt/flexarm/deploy/profiles/flexarm.xml
WORKDIR /var/lib/flexarm
CMD ["flexarm-monitor", "--help"]
