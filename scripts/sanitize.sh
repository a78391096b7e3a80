#!/usr/bin/env bash
# Sanitizer and fuzzing step of CI (issue 10, item 7; docs/deploy.md "Sanitizers and fuzzing"):
#  1. configures a clang build (build-asan) with AddressSanitizer + UndefinedBehaviorSanitizer (-DALMA_SANITIZE=ON)
#     and libFuzzer (-DALMA_FUZZ=ON), -O1 -g1;
#  2. builds a documented subset of the unit tests (below) and every fuzz target (target alma_fuzzers);
#  3. runs that subset with halt_on_error=1 (any ASan/UBSan report fails the test), then every fuzzer (ctest label
#     "fuzz") for its time budget (alma_add_fuzzer SECONDS, 60 s each), two at a time.
# Subset (unit tests of the parsers and numerical cores; the DDS end-to-end and allocation-counting tests are left
# to the ordinary build): runtime params/topic names/pub-sub/lifecycle, data-dir lookup, model loading and dynamics,
# ocp_solver LQ/KKT and robustness, WBC QP and hierarchical QP, joint law, planner scenarios, DDS security.
#   usage: scripts/sanitize.sh            (BUILD_DIR default build-asan, JOBS default nproc)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
build_dir="${BUILD_DIR:-build-asan}"
jobs="${JOBS:-$(nproc)}"
tests=(
  runtime_params_test runtime_topic_name_test runtime_pubsub_test runtime_lifecycle_test paths_test
  test_model_loading test_model_dynamics
  ocp_solver_lq_test ocp_solver_robustness_test
  test_qp_solver test_hierarchical_qp test_joint_law
  planner_scenario_test security_test
)
start=$(date +%s)
echo "== sanitize: configure $build_dir (clang, ASan + UBSan, libFuzzer)"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DALMA_SANITIZE=ON -DALMA_FUZZ=ON > "$build_dir.configure.log" 2>&1 || { cat "$build_dir.configure.log"; exit 1; }
# Only targets that exist in this tree (components come and go).
available="$(cmake --build "$build_dir" --target help | sed -n 's/^\.\.\. \([A-Za-z0-9_]*\).*/\1/p')"
found=()
for t in "${tests[@]}"; do
  if grep -qx "$t" <<< "$available"; then found+=("$t"); else echo "sanitize: no target $t here, skipped"; fi
done
targets=("${found[@]}")
if grep -qx alma_fuzzers <<< "$available"; then targets+=(alma_fuzzers); fi
echo "== sanitize: build ${targets[*]}"
cmake --build "$build_dir" -j"$jobs" --target "${targets[@]}"
built=$(date +%s)

# new_delete_type_mismatch=0: Fast DDS 2.9 itself (libfastrtps, not instrumented) deletes its RTPSReader/RTPSWriter
# members with a mismatched size in every endpoint destructor; every other check stays on. Leak suppressions are
# third-party only (scripts/lsan.supp).
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:new_delete_type_mismatch=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$here/scripts/lsan.supp:print_suppressions=0"
regex="^($(IFS='|'; echo "${found[*]}"))\$"
cd "$build_dir"
echo "== sanitize: unit tests ($regex)"
status=0
ctest --output-on-failure --timeout 900 -j1 -R "$regex" || status=1
tested=$(date +%s)
echo "== sanitize: fuzzers (label fuzz)"
ctest --output-on-failure --timeout 900 -j2 -L '^fuzz$' || status=1
done_at=$(date +%s)
echo "sanitize: build $((built - start)) s, unit tests $((tested - built)) s, fuzzers $((done_at - tested)) s," \
     "total $((done_at - start)) s"
exit $status
