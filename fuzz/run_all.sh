#!/usr/bin/env bash
# Run every fuzz target for SECONDS (default 600) each, one after another (the machine is
# shared: one job, one worker). Seed the corpora first (small valid files of every format,
# written by stardec's writers):
#   STARDEC_FUZZ_SEEDS=fuzz/corpus cargo test --release --test fuzz_regressions seeds
# Prints one summary line per target: executions, coverage, features, crashes.
# Usage: bash fuzz/run_all.sh [SECONDS] [TARGET...]
set -uo pipefail
cd "$(dirname "$0")"
secs=${1:-600}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(obj ply vtk vtu gmsh stl off medit tetgen validate_grid validate_parsed validate_tets)
fi
bin=target/x86_64-unknown-linux-gnu/release
mkdir -p artifacts/logs corpus
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t" "artifacts/$t"
  log="artifacts/logs/$t.log"
  # (-jobs=1 runs one worker process whose output libFuzzer writes to fuzz-0.log.)
  rm -f fuzz-0.log
  "$bin/$t" "corpus/$t" -max_total_time="$secs" -jobs=1 -workers=1 -rss_limit_mb=2048 \
    -max_len=65536 -timeout=20 -artifact_prefix="artifacts/$t/" -print_final_stats=1 \
    >"artifacts/logs/$t.driver.log" 2>&1
  rc=$?
  if [ -f fuzz-0.log ]; then mv fuzz-0.log "$log"; else cp "artifacts/logs/$t.driver.log" "$log"; fi
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  execs=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}')
  crashes=$(ls "artifacts/$t" | wc -l)
  echo "$t: rc=$rc execs=${execs:-?} last: ${last:-none} artifacts=$crashes"
done
