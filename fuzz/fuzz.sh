#!/usr/bin/env bash
# Builds the fuzz targets (nightly, -O, address sanitizer) and fuzzes each for SECONDS inside
# sandbox.sh, seeded from the corpora below, new inputs kept in corpus/<target>/, crashes written
# to artifacts/<target>/. Exits 1 if any target found a crash, a hang (-timeout) or an
# out-of-memory (-rss_limit_mb), or if an input in found/<target>/ (faults found earlier, run
# first as seeds) still fails.
#
# Usage: fuzz/fuzz.sh [SECONDS (default 60)] [TARGET...] (default: all five)
# Environment: FUZZ_SANITIZER=none builds without the address sanitizer (CI; default address);
# FUZZ_JOBS=2 runs two targets at a time (one per core); FUZZ_FLAGS adds libFuzzer
# flags; FUZZ_NO_BUILD=1 uses the binaries already built.
set -euo pipefail
cd "$(dirname "$0")"
secs="${1:-60}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(obj_load experiment_parse scene_parse run_folder report_sinks)
jobs="${FUZZ_JOBS:-1}"
if [ -n "${FUZZ_NO_BUILD:-}" ]; then
  :
elif [ $# -eq 0 ]; then
  cargo +nightly fuzz build -O -s "${FUZZ_SANITIZER:-address}" # every target in one build
else
  for t in "${targets[@]}"; do cargo +nightly fuzz build -O -s "${FUZZ_SANITIZER:-address}" "$t"; done
fi
bin="target/$(rustc +nightly -vV | sed -n 's/^host: //p')/release"
./make_seeds.sh

seeds() {
  case "$1" in
    obj_load) echo ../crates/tracer/tests/corpus/obj ../meshes ;;
    experiment_parse) echo ../experiments ../crates/cullbench/tests/corpus/experiments ;;
    scene_parse) echo seeds/scene_parse ../crates/cullbench/tests/corpus/scenes ../experiments ;;
    run_folder) echo seeds/run_folder ;;
    report_sinks) echo seeds/report_sinks ;;
  esac
  if [ -d "found/$1" ]; then echo "found/$1"; fi
}
flags() { if [ "$1" = obj_load ]; then echo -max_len=65536; fi; }

# One target; the verdict goes to artifacts/<target>/verdict, the libFuzzer output to last.log.
fuzz_one() {
  local t="$1" log="artifacts/$1/last.log" status
  mkdir -p "corpus/$t" "artifacts/$t"
  # shellcheck disable=SC2046
  if ./sandbox.sh "$bin/$t" "corpus/$t" $(seeds "$t") -artifact_prefix="artifacts/$t/" \
    -max_total_time="$secs" -timeout=10 -rss_limit_mb=4096 -report_slow_units=1 -print_final_stats=1 \
    $(flags "$t") ${FUZZ_FLAGS:-} >"$log" 2>&1; then
    status=ok
  else
    status="FAILED (exit $?)"
  fi
  stat() { sed -n "s/^stat::$1: *//p" "$log" | tail -n 1; }
  local took
  took="$(grep -o 'Done [0-9]* runs in [0-9]* second' "$log" | awk '{print $5 " s"}' || true)"
  echo "$t: $status, $(stat number_of_executed_units) executions in ${took:-"(stopped)"}," \
    "$(stat new_units_added) new inputs, slowest input $(stat slowest_unit_time_sec) s," \
    "peak RSS $(stat peak_rss_mb) MB" >"artifacts/$t/verdict"
  [ "$status" = ok ]
}

echo "fuzz.sh: ${targets[*]}, $secs s each, $jobs at a time"
running=0
for t in "${targets[@]}"; do
  if [ "$running" -ge "$jobs" ]; then
    wait -n || true
    running=$((running - 1))
  fi
  fuzz_one "$t" &
  running=$((running + 1))
done
wait || true

failed=()
for t in "${targets[@]}"; do
  cat "artifacts/$t/verdict"
  log="artifacts/$t/last.log"
  if ! grep -q "^$t: ok" "artifacts/$t/verdict"; then
    failed+=("$t")
    grep -E -B2 -A30 'panicked at|ERROR: libFuzzer' "$log" | head -n 60 || true
    grep -E '^(artifact_prefix|Test unit written|Base64)' "$log" || true
  fi
  if grep -q '^Slowest unit:' "$log"; then
    echo "$t: inputs over 1 s (libFuzzer saved them as artifacts/$t/slow-unit-*):"
    grep '^Slowest unit:' "$log" | tail -n 3
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz.sh: crash, hang or out-of-memory in: ${failed[*]}; inputs in fuzz/artifacts/<target>/" >&2
  exit 1
fi
