#!/usr/bin/env bash
# run_fuzz.sh: builds the libFuzzer targets of tests/fuzz with clang and runs each for a while.
#
#   tools/fuzz/run_fuzz.sh [--seconds S] [--build-dir DIR] [--jobs N]
#
# Configures DIR (default build-fuzz/) with CC=clang CXX=clang++, builds fuzz_config and
# fuzz_csv (-fsanitize=fuzzer,address), and runs each for S seconds (default 10) on its corpus
# in DIR/corpus/<target>, seeded with deploy/config/paper.yaml, tests/fuzz/seeds/config
# (inputs that once failed) and tests/fuzz/seeds/csv; an input that takes more than 10 s is
# a hang. Exits 0 when no target found anything, 1 when one
# did (the input is saved as DIR/fuzz/crash-* and the target's output says what failed), 77
# when clang++ or libFuzzer is not installed (tools/lab deps installs clang and
# libclang-rt-14-dev).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
SECONDS_PER_TARGET=10
BUILD="$ROOT/build-fuzz"
JOBS="${FLEXARM_JOBS:-$(nproc)}"
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) SECONDS_PER_TARGET="${2:?--seconds needs a number}"; shift 2 ;;
    --build-dir) BUILD="${2:?--build-dir needs a directory}"; shift 2 ;;
    --jobs) JOBS="${2:?--jobs needs a number}"; shift 2 ;;
    -h|--help) sed -n '2,15p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "run_fuzz: unknown option '$1'" >&2; exit 1 ;;
  esac
done

CLANGXX="$(command -v clang++ || command -v clang++-14 || true)"
CLANG="$(command -v clang || command -v clang-14 || true)"
if [ -z "$CLANGXX" ] || [ -z "$CLANG" ]; then
  echo "run_fuzz: clang++ not found; fuzzing skipped (tools/lab deps installs clang)"
  exit 77
fi
probe="$(mktemp -d)"
trap 'rm -rf "$probe"' EXIT
printf 'extern "C" int LLVMFuzzerTestOneInput(const char*, unsigned long) { return 0; }\n' \
  > "$probe/p.cpp"
if ! "$CLANGXX" -fsanitize=fuzzer "$probe/p.cpp" -o "$probe/p" 2>/dev/null; then
  echo "run_fuzz: clang++ has no libFuzzer runtime; fuzzing skipped (install libclang-rt-14-dev)"
  exit 77
fi

if [ ! -f "$BUILD/build.ninja" ]; then
  echo "run_fuzz: configuring $BUILD with $CLANGXX"
  CC="$CLANG" CXX="$CLANGXX" cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Debug \
    >"$BUILD.configure.log" 2>&1 || { cat "$BUILD.configure.log" >&2; exit 1; }
fi
cmake --build "$BUILD" -j "$JOBS" --target fuzz_config fuzz_csv >/dev/null

mkdir -p "$BUILD/corpus/config" "$BUILD/corpus/csv"
cp -n "$ROOT/deploy/config/paper.yaml" "$BUILD/corpus/config/paper.yaml" 2>/dev/null || true
cp -n "$ROOT"/tests/fuzz/seeds/csv/* "$BUILD/corpus/csv/" 2>/dev/null || true
cp -n "$ROOT"/tests/fuzz/seeds/config/* "$BUILD/corpus/config/" 2>/dev/null || true

status=0
for target in config csv; do
  echo "run_fuzz: fuzz_$target for ${SECONDS_PER_TARGET} s"
  if ! (cd "$BUILD/fuzz" && ./"fuzz_$target" -max_total_time="$SECONDS_PER_TARGET" -timeout=10 \
          -rss_limit_mb=2048 -print_final_stats=1 "$BUILD/corpus/$target" \
          >"$BUILD/fuzz_$target.log" 2>&1); then
    echo "run_fuzz: fuzz_$target found a failure:" >&2
    tail -40 "$BUILD/fuzz_$target.log" >&2
    status=1
  else
    grep -E '^stat::number_of_executed_units|^#[0-9]+.*DONE' "$BUILD/fuzz_$target.log" |
      sed "s/^/  fuzz_$target: /" || true
  fi
done
exit "$status"
