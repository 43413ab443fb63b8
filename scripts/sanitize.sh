#!/usr/bin/env bash
# Builds the C API misuse tests with AddressSanitizer + UndefinedBehaviorSanitizer in build/asan
# (RelWithDebInfo: -O2 -g, so the stream part stays fast) and runs them. Not part of
# scripts/test.sh: instrumenting the engine and its components is a second full build (about
# 20 minutes on 2 cores), beyond the suite's 10-minute budget.
#
#   scripts/sanitize.sh                  the C API tests (bindings_c.misuse_and_stream)
#   SANITIZE_TARGETS="c_api_test render_test" \
#   SANITIZE_TESTS='^(bindings_c\.misuse_and_stream|render_test\..*)$' scripts/sanitize.sh
#                                        more targets, and a ctest regex of their tests
#
# A finding fails the test: ASan aborts on the first error, UBSan does too
# (-fno-sanitize-recover=undefined, cmake/SonarmapSanitize.cmake), LeakSanitizer fails the run at
# exit. System libraries (Embree, TBB, OpenVDB, OpenCV) are not instrumented, so their own bugs
# stay invisible here.
set -euo pipefail
cd "$(dirname "$0")/.."

build=${SANITIZE_BUILD_DIR:-build/asan}
targets=${SANITIZE_TARGETS:-c_api_test}
tests=${SANITIZE_TESTS:-'^bindings_c\.misuse_and_stream$'}
jobs=${SANITIZE_JOBS:-2}

cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSONARMAP_SANITIZE=address,undefined \
    -DSONARMAP_BUILD_BENCH=OFF -DSONARMAP_BUILD_TESTS=ON >/dev/null
# shellcheck disable=SC2086  # a list of targets
cmake --build "$build" -j "$jobs" --target $targets

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest --test-dir "$build" -R "$tests" --output-on-failure
