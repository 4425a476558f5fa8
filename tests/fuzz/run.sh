#!/usr/bin/env bash
# make fuzz: runs every libFuzzer target of BUILD (tests/fuzz/CMakeLists.txt) for SECONDS each, one after another.
#   tests/fuzz/run.sh BUILD SECONDS [target ...]
# Seeds: tests/fuzz/corpus/TARGET/ (committed) and the real fixtures in ../shared/fixtures where the format has one.
# New inputs go to BUILD/corpus/TARGET/ (not the source tree; `-merge=1` them into corpus/ to keep them); a crash's
# input is written to tests/fuzz/crashes/TARGET/ for test_reliability_fuzz_regressions. Prints a table of
# seconds run (less than SECONDS where a finding stopped it), executions, coverage (edges, libFuzzer's "cov") and
# features per target, also left in BUILD/fuzz-summary.md.
set -uo pipefail
build=$1 seconds=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)
shared=$(cd "$here/../../../shared" 2>/dev/null && pwd || true)
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(anipose_csv dlc_csv dlc_h5 sleap_h5 dannce_mat keypoints_auto keypoint_map dataset_folder
                                    calibration_toml safetensors ply obj surface_csv surface_h5)
summary=$build/fuzz-summary.md
# Leaks inside libhdf5 / libmatio on malformed files are theirs (lsan.supp says which and why).
export LSAN_OPTIONS="suppressions=$here/lsan.supp:print_suppressions=0"
# A request too large to allocate returns NULL, as malloc does outside ASan (libhdf5 then reports an error, which
# the reader turns into an InputError); allocations that succeed are still bounded by -rss_limit_mb below.
export ASAN_OPTIONS="allocator_may_return_null=1"
printf '| target | seconds | executions | exec/s | edges (cov) | features (ft) | corpus | new findings |\n|---|---|---|---|---|---|---|---|\n' >"$summary"
failed=0
for t in "${targets[@]}"; do
  seeds=("$here/corpus/$t")
  case $t in
    dannce_mat) seeds+=("$shared/fixtures/dannce") ;;
    sleap_h5) seeds+=("$shared/fixtures/sleap_anipose") ;;
    calibration_toml) seeds+=("$shared/fixtures/anipose") ;;
  esac
  mkdir -p "$build/corpus/$t" "$here/crashes/$t"
  log=$build/fuzz-$t.log
  kept=$(ls "$here/crashes/$t" | wc -l)
  start=$SECONDS
  # -rss_limit_mb: a reader that allocates what a header claims shows up as an out-of-memory finding; -timeout: an
  # input that takes 30 s (ASan makes libmatio's frees slow: 15 s seen for what takes 40 ms without it).
  "$build/fuzz_$t" -max_total_time="$seconds" -print_final_stats=1 -rss_limit_mb=2048 -timeout=30 \
      -artifact_prefix="$here/crashes/$t/" "$build/corpus/$t" "${seeds[@]}" >"$log" 2>&1
  rc=$?
  took=$((SECONDS - start))
  done_line=$(grep -E '^#[0-9]+.*(DONE|pulse|NEW|REDUCE|INITED)' "$log" | tail -n 1)
  execs=$(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -Eo '[0-9]+$' || echo '?')
  rate=$(grep -Eo 'stat::average_exec_per_sec: *[0-9]+' "$log" | grep -Eo '[0-9]+$' || echo '?')
  cov=$(grep -Eo 'cov: [0-9]+' <<<"$done_line" | grep -Eo '[0-9]+' || echo '?')
  ft=$(grep -Eo 'ft: [0-9]+' <<<"$done_line" | grep -Eo '[0-9]+' || echo '?')
  corp=$(grep -Eo 'corp: [0-9]+' <<<"$done_line" | grep -Eo '[0-9]+' || echo '?')
  crashes=$(( $(ls "$here/crashes/$t" | wc -l) - kept ))
  printf '| %s | %s | %s | %s | %s | %s | %s | %s |\n' "$t" "$took" "$execs" "$rate" "$cov" "$ft" "$corp" "$crashes" >>"$summary"
  if [ $rc -ne 0 ]; then
    failed=1
    echo "== fuzz_$t: a finding (exit $rc); its input is in tests/fuzz/crashes/$t/"
    grep -E -A 30 'ERROR: |==ERROR|deadly signal|uncaught exception|out-of-memory|timeout' "$log" | head -n 60
  fi
done
cat "$summary"
exit $failed
