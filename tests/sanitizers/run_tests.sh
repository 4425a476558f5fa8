#!/usr/bin/env bash
# Runs test binaries of a sanitizer build (make test-asan / make test-tsan) and fails on any sanitizer report.
#   tests/sanitizers/run_tests.sh address|thread BUILD_DIR JOBS test_a test_b ...
# Each binary runs whole (one process: its shared fixtures are built once), JOBS at a time, with the options
# below. Reports go to files (log_path), so one written by a child process (the CLI tests run the built tool)
# fails the run as well as one in the test itself. Prints, per binary, the tests run and the seconds taken.
set -uo pipefail
kind=$1 build=$2 jobs=$3
shift 3
here=$(cd "$(dirname "$0")" && pwd)
logs=$build/sanitizer-logs
rm -rf "$logs" && mkdir -p "$logs"
logs=$(cd "$logs" && pwd)
case $kind in
  address)
    export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:log_path=$logs/report:log_exe_name=1"
    export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:log_path=$logs/report:log_exe_name=1"
    export LSAN_OPTIONS="suppressions=$here/lsan.supp:print_suppressions=0"
    # The Vulkan loader unloads lavapipe when a test destroys its instance; LeakSanitizer, which runs at exit, then
    # sees the driver's (and LLVM's) allocations as "<unknown module>" and no suppression can name them. Preloaded,
    # the driver stays mapped, its frames keep their library's name, and lsan.supp applies to them alone.
    lvp=$(grep -ho '"library_path": *"[^"]*lvp[^"]*"' /usr/share/vulkan/icd.d/*.json 2>/dev/null | head -n 1 | sed 's/.*: *"//; s/"$//')
    if [ -n "$lvp" ] && [ -f "$lvp" ]; then
      export LD_PRELOAD="$lvp" ASAN_OPTIONS="$ASAN_OPTIONS:verify_asan_link_order=0"
    fi
    ;;
  thread)
    export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:log_path=$logs/report:log_exe_name=1:suppressions=$here/tsan.supp"
    ;;
  *) echo "run_tests.sh: kind must be address or thread, not '$kind'" >&2; exit 2 ;;
esac
export LP_NUM_THREADS=2  # as ctest runs them (tests/CMakeLists.txt)

run_one() {
  local t=$1 start=$SECONDS
  (cd "$build/tests" && "./$t" --gtest_brief=1) >"$logs/$t.out" 2>&1
  local rc=$? n
  n=$(grep -Eo '^\[  PASSED  \] [0-9]+ test' "$logs/$t.out" | grep -Eo '[0-9]+' || echo 0)
  printf '%-34s exit %3d  %4s tests passed  %5d s\n' "$t" "$rc" "$n" $((SECONDS - start))
  [ $rc -eq 0 ] || { tail -n 60 "$logs/$t.out"; return 1; }
}
export -f run_one
export build logs
start=$SECONDS
printf '%s\n' "$@" | xargs -P "$jobs" -I{} bash -c 'run_one {}' | tee "$logs/summary.txt"
status=${PIPESTATUS[1]}
reports=$(ls "$logs" | grep '^report' || true)
if [ -n "$reports" ]; then
  for r in $reports; do echo "== $r"; head -n 80 "$logs/$r"; done
  echo "sanitizer ($kind): reports written (above): FAILED"
  exit 1
fi
total=$(awk '{s += $4} END {print s + 0}' "$logs/summary.txt")
echo "sanitizer ($kind): $# binaries, $total tests passed, no reports, $((SECONDS - start)) s"
[ "$status" -eq 0 ] || { echo "sanitizer ($kind): a test binary failed"; exit 1; }
