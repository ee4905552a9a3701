# Sourced by tests/compose/compose_test.sh: a private podman (Debian's podman 4.3 with the runc
# runtime) serving the Docker API on a socket, for Debian's docker-compose (v1), with every
# file it writes under one folder of the build tree:
#
#   PODMAN_HOME/containers.conf   runc, cgroupfs, host network by default, ulimits below the
#                                 hard limits, catatonit for `init: true`   (CONTAINERS_CONF)
#   PODMAN_HOME/storage.conf      graphroot PODMAN_HOME/storage, runroot PODMAN_HOME/run
#                                                                   (CONTAINERS_STORAGE_CONF)
#   PODMAN_HOME/registries.conf   no registry to search: images are made here
#                                                           (CONTAINERS_REGISTRIES_CONF)
#   PODMAN_HOME/base/             the Debian bookworm base image (debootstrap --variant=minbase,
#                                 podman import), remade when older than FLEXARM_BASE_MAX_DAYS
#   PODMAN_HOME/debs/             the packages debootstrap and the image's apt take before they
#                                 download, seeded from this machine's /var/cache/apt/archives
#
# Nothing of the machine's own configuration (/etc/containers, /var/lib/containers) is used
# or changed.

# podman_env_init PODMAN_HOME: writes the configuration, exports the variables podman reads.
podman_env_init() {
  PODMAN_HOME="$1"
  mkdir -p "$PODMAN_HOME"/{storage,run,tmp,networks,volumes,base,debs}
  cat >"$PODMAN_HOME/containers.conf" <<CONF
[containers]
default_ulimits = ["nofile=1024:1024", "nproc=1024:1024"]
netns = "host"
init_path = "/usr/bin/catatonit"
log_driver = "k8s-file"

[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
events_logger = "file"
events_logfile_path = "$PODMAN_HOME/events.log"
tmp_dir = "$PODMAN_HOME/tmp"
volume_path = "$PODMAN_HOME/volumes"
image_default_transport = "docker://"

[network]
network_config_dir = "$PODMAN_HOME/networks"
CONF
  cat >"$PODMAN_HOME/storage.conf" <<CONF
[storage]
driver = "overlay"
graphroot = "$PODMAN_HOME/storage"
runroot = "$PODMAN_HOME/run"
CONF
  cat >"$PODMAN_HOME/registries.conf" <<CONF
unqualified-search-registries = []
short-name-mode = "permissive"
CONF
  export CONTAINERS_CONF="$PODMAN_HOME/containers.conf"
  export CONTAINERS_STORAGE_CONF="$PODMAN_HOME/storage.conf"
  export CONTAINERS_REGISTRIES_CONF="$PODMAN_HOME/registries.conf"
  export TMPDIR="$PODMAN_HOME/tmp"
}

# podman_missing: prints why podman cannot run containers here (empty: it can).
podman_missing() {
  local t
  for t in podman runc debootstrap docker-compose catatonit; do
    command -v "$t" >/dev/null 2>&1 || { echo "$t is not installed (tools/lab deps installs it)"; return; }
  done
  [ "$(id -u)" -eq 0 ] || { echo "podman needs root here (the rootless set-up is not covered)"; return; }
  grep -qw overlay /proc/filesystems 2>/dev/null || modprobe overlay 2>/dev/null ||
    { echo "the kernel has no overlay filesystem"; return; }
}

# podman_service_start SOCKET LOG: the Docker API on unix://SOCKET until podman_service_stop.
podman_service_start() {
  PODMAN_SOCK="$1"
  rm -f "$PODMAN_SOCK"
  podman system service --time=0 "unix://$PODMAN_SOCK" >"$2" 2>&1 &
  PODMAN_SERVICE_PID=$!
  export DOCKER_HOST="unix://$PODMAN_SOCK"
  local i
  for i in $(seq 1 100); do
    if [ -S "$PODMAN_SOCK" ] && curl -sf --unix-socket "$PODMAN_SOCK" http://d/_ping >/dev/null 2>&1; then
      return 0
    fi
    kill -0 "$PODMAN_SERVICE_PID" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}

# podman_service_stop: ends the service, then takes down what podman left mounted under
# PODMAN_HOME (its storage's own bind mount, a container's shm): podman mounts them again when
# it needs them, and the build tree can be removed with a plain rm -rf.
podman_service_stop() {
  if [ -n "${PODMAN_SERVICE_PID:-}" ]; then
    kill -TERM "$PODMAN_SERVICE_PID" 2>/dev/null || true
    wait "$PODMAN_SERVICE_PID" 2>/dev/null || true
    PODMAN_SERVICE_PID=""
  fi
  rm -f "${PODMAN_SOCK:-}"
  [ -n "${PODMAN_HOME:-}" ] || return 0
  local m
  awk -v home="$PODMAN_HOME/" 'index($2, home) == 1 {print $2}' /proc/self/mounts | sort -r |
    while IFS= read -r m; do umount "$m" 2>/dev/null || umount -l "$m" 2>/dev/null || true; done
}

# apt_archive_seed DIR: DIR, the packages (.deb) the image's debootstrap and apt use before
# they download (debootstrap --cache-dir, podman build -v DIR:/var/cache/apt/archives), given
# the ones this machine's apt has already downloaded (/var/cache/apt/archives: the packages
# tools/lab deps installed), as hard links where it can (the same file system), else copies.
# Only a cache: a package of another version is downloaded, and what is downloaded is kept.
apt_archive_seed() {
  local dir="$1" f
  mkdir -p "$dir"
  for f in /var/cache/apt/archives/*.deb; do
    [ -f "$f" ] || continue
    [ -e "$dir/${f##*/}" ] || ln "$f" "$dir/" 2>/dev/null || cp "$f" "$dir/" 2>/dev/null || true
  done
}

# base_image LOG: (PODMAN_HOME/debs as debootstrap's package cache: apt_archive_seed first)
# the Dockerfile's bases (debian:bookworm, debian:bookworm-slim) in the local
# storage: debootstrap --variant=minbase bookworm from the machine's Debian mirror, imported
# with podman import, both tags on the one image. Kept while younger than
# FLEXARM_BASE_MAX_DAYS days (default 7: a week's Debian updates), stamp in PODMAN_HOME/base.
base_image() {
  local log="$1" stamp="$PODMAN_HOME/base/stamp" max_days="${FLEXARM_BASE_MAX_DAYS:-7}"
  if [ -f "$stamp" ] && [ -n "$(find "$stamp" -mtime -"$max_days" 2>/dev/null)" ] &&
    podman image exists docker.io/library/debian:bookworm &&
    podman image exists docker.io/library/debian:bookworm-slim; then
    echo "base image: kept (made $(cat "$stamp"))" >>"$log"
    return 0
  fi
  local mirror root="$PODMAN_HOME/base/rootfs"
  mirror="$(awk '/^URIs:/ && $2 ~ /\/debian\/?$/ {print $2; exit}' /etc/apt/sources.list.d/*.sources 2>/dev/null)"
  [ -n "$mirror" ] || mirror="$(awk '$1 == "deb" && $3 == "bookworm" {print $2; exit}' /etc/apt/sources.list 2>/dev/null)"
  [ -n "$mirror" ] || mirror=http://deb.debian.org/debian
  rm -rf "$root"
  echo "base image: debootstrap --variant=minbase bookworm $mirror" >>"$log"
  debootstrap --variant=minbase --cache-dir="$PODMAN_HOME/debs" bookworm "$root" "$mirror" \
    >>"$log" 2>&1 || return 1
  # What the Debian images have: no recommends, dpkg without a sync per file (Debian's own
  # images: docker-apt-speedup), the security updates.
  cat >"$root/etc/apt/apt.conf.d/90flexarm" <<'CONF'
APT::Install-Recommends "false";
APT::Install-Suggests "false";
CONF
  echo force-unsafe-io >"$root/etc/dpkg/dpkg.cfg.d/90flexarm-unsafe-io"
  cat >"$root/etc/apt/sources.list" <<CONF
deb $mirror bookworm main
deb $mirror bookworm-updates main
deb http://deb.debian.org/debian-security bookworm-security main
CONF
  rm -rf "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/*
  tar -C "$root" -c . | podman import --change 'CMD ["bash"]' - docker.io/library/debian:bookworm >>"$log" 2>&1 ||
    return 1
  podman tag docker.io/library/debian:bookworm docker.io/library/debian:bookworm-slim >>"$log" 2>&1 || return 1
  rm -rf "$root"
  date -u +%Y-%m-%dT%H:%M:%SZ >"$stamp"
}
