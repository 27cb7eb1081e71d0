#!/usr/bin/env bash
# The whole test suite, with the Khronos validation layer required in every test: any
# validation error, synchronization hazard or leak fails the test that caused it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash ci/setup.sh
export COAL_VALIDATION=1
# Tests must not depend on (or pollute) a developer's shader and pipeline caches.
export COAL_CACHE_DIR="${COAL_CACHE_DIR:-$(mktemp -d)}"
cargo test --workspace --locked "$@"
# Then a short fuzzing pass over every loader (COAL_FUZZ_SECONDS each, 60 by default; 0 skips it).
if [ "${COAL_FUZZ_SECONDS:-60}" != 0 ]; then
    bash ci/fuzz.sh
fi
