#!/usr/bin/env bash
# Fuzzes every loader for a short, time-bounded pass: each cargo-fuzz target in fuzz/ runs for
# COAL_FUZZ_SECONDS (default 60) from its checked-in seeds (fuzz/corpus/TARGET) plus what earlier
# runs on this machine added (fuzz/work/corpus/TARGET). Any crash, panic, leak, timeout or
# out-of-memory fails the script and prints the input that caused it; save that input under
# fuzz/regressions/TARGET/ so engine/tests/fuzz_regressions.rs keeps it fixed.
# Longer local runs: COAL_FUZZ_SECONDS=600 bash ci/fuzz.sh [TARGET...]
# Installs cargo-fuzz and a nightly toolchain (cargo-fuzz needs one) when they are missing.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds="${COAL_FUZZ_SECONDS:-60}"
# libFuzzer's limits: an input taking longer than `timeout` seconds is a hang, one process over
# `rss` MiB or a single allocation over `malloc` MiB is an out-of-memory. The loaders bound
# images to 32 Mi texels (512 MiB as RGBA32F), so more than that is a size guard missing.
timeout_s="${COAL_FUZZ_TIMEOUT:-20}"
rss_mb="${COAL_FUZZ_RSS_MB:-2048}"
malloc_mb="${COAL_FUZZ_MALLOC_MB:-768}"

if ! rustup run nightly rustc --version >/dev/null 2>&1; then
    echo "coal: installing the nightly toolchain for cargo-fuzz" >&2
    rustup toolchain install nightly --profile minimal --no-self-update
fi
if ! cargo +nightly fuzz --version 2>/dev/null | grep -q "0\.13\."; then
    echo "coal: installing cargo-fuzz 0.13.2" >&2
    cargo +nightly install cargo-fuzz --version 0.13.2 --locked
fi

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    mapfile -t targets < <(cd fuzz && cargo +nightly fuzz list)
fi

cd fuzz
# -a: overflow checks and debug assertions on, as in the debug builds users and tests run, so
# arithmetic that would panic there is found here too.
cargo +nightly fuzz build -a
status=0
for target in "${targets[@]}"; do
    work="work/corpus/$target"
    artifacts="work/artifacts/$target/"
    mkdir -p "$work" "$artifacts"
    dict=()
    [ -f "dict/$target.dict" ] && dict=("-dict=dict/$target.dict")
    log="work/$target.log"
    echo "coal: fuzzing $target for ${seconds}s" >&2
    # New inputs go to the first corpus folder only, so the checked-in seeds stay as they are.
    if cargo +nightly fuzz run -a "$target" "$work" "corpus/$target" -- \
        -max_total_time="$seconds" -timeout="$timeout_s" -rss_limit_mb="$rss_mb" \
        -malloc_limit_mb="$malloc_mb" -artifact_prefix="$artifacts" -print_final_stats=1 \
        "${dict[@]}" >"$log" 2>&1; then
        grep -E "^stat::number_of_executed_units|^Done [0-9]+ runs" "$log" | tail -n 1 | sed "s/^/coal: $target: /" >&2
    else
        status=1
        echo "coal: fuzz target $target FAILED; its log is fuzz/$log:" >&2
        grep -E "ERROR|panicked|SUMMARY|Test unit written to|^Base64" "$log" | head -n 20 >&2 || tail -n 40 "$log" >&2
        for a in "$artifacts"*; do
            [ -f "$a" ] && echo "coal: artifact fuzz/$a (copy it to fuzz/regressions/$target/)" >&2
        done
    fi
done
exit $status
