#!/usr/bin/env bash
# Runs the libFuzzer targets built by mk/fuzz.mk (build/fuzz/fuzz_<name>).
#   tests/fuzz/run.sh test 0 NAME...     make test's part: the committed corpus,
#                                        then a fixed number of fuzzed inputs
#                                        (-seed=1: the same inputs every run);
#                                        closes with "fuzz: N passed, N failed"
#   tests/fuzz/run.sh fuzz SECONDS NAME...   make fuzz: each target for SECONDS
#                                        from build/fuzz/corpus/NAME/ (kept between
#                                        runs) and the committed corpus, which is then
#                                        re-minimized: tests/fuzz/corpus/NAME/;
#                                        crashes saved to build/fuzz/artifacts/NAME/
# Logs in build/fuzz/logs/. A crash, sanitizer report or failed check fails
# the target (and the run).
set -u
mode=$1; seconds=$2; shift 2
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root" || exit 2
logs=build/fuzz/logs
mkdir -p "$logs"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
command -v llvm-symbolizer-14 >/dev/null && export ASAN_SYMBOLIZER_PATH=${ASAN_SYMBOLIZER_PATH:-$(command -v llvm-symbolizer-14)}

# Longest input per target: a few frames, a config file, a small dataset,
# a small image.
max_len() {
    case $1 in
        mavlink | signing_key) echo 600 ;;
        page_message) echo 1200 ;;
        route | tum) echo 1024 ;;
        png) echo 8192 ;;
        *) echo 4096 ;;
    esac
}
# make test's number of fuzzed inputs per target: about 5-10 s each here.
test_runs() {
    case $1 in
        route | signing_key | tum | mosaic_file | map_file | page_message | mosaic_chunk) echo 20000 ;;
        mavlink) echo 150000 ;;
        command_link | telemetry_reader) echo 60000 ;;
        mjpeg | png) echo 50000 ;;
        dataset) echo 16000 ;;
        config) echo 10000 ;;
        *) echo 10000 ;;
    esac
}

stat_of() {  # the value of libFuzzer's "stat::NAME: V" in a log, or 0
    local v
    v=$(grep -o "^stat::$2: *[0-9]*" "$1" | tail -1 | tr -dc '0-9')
    echo "${v:-0}"
}

corpus_desc() {
    local dir=$1
    printf '%d files, %d bytes' "$(find "$dir" -type f | wc -l)" \
        "$(find "$dir" -type f -printf '%s\n' | awk '{ s += $1 } END { print s + 0 }')"
}

run_test() {
    local passed=0 failed=0 broken=()
    for name in "$@"; do
        local bin=build/fuzz/fuzz_$name corpus=tests/fuzz/corpus/$name log=$logs/$name.test.log
        local work art
        work=$(mktemp -d) art=build/fuzz/test-artifacts/$name/
        mkdir -p "$art"
        local start=$SECONDS
        # New inputs go to the scratch directory, not the committed corpus.
        "$bin" -seed=1 -runs="$(test_runs "$name")" -max_len="$(max_len "$name")" \
            -dict="tests/fuzz/dict/$name.dict" -timeout=10 -max_total_time=120 \
            -artifact_prefix="$art" -print_final_stats=1 "$work" "$corpus" >"$log" 2>&1
        local rc=$?
        rm -rf "$work"
        local runs
        runs=$(stat_of "$log" number_of_executed_units)
        if [ "$rc" -eq 0 ]; then
            passed=$((passed + 1))
            printf '  ok    fuzz_%-22s %7d inputs %3d s\n' "$name" "$runs" $((SECONDS - start))
        else
            failed=$((failed + 1))
            broken+=("$log")
            printf '  FAIL  fuzz_%-22s (exit %d, log %s, input in %s)\n' "$name" "$rc" "$log" "$art"
        fi
    done
    for log in "${broken[@]+"${broken[@]}"}"; do
        echo "---- $log"
        grep -v '^"' "$log" | tail -30
    done
    echo "fuzz: $passed passed, $failed failed"
    [ "$failed" -eq 0 ]
}

run_fuzz() {
    local total_crashes=0
    local report=()
    for name in "$@"; do
        local bin=build/fuzz/fuzz_$name corpus=tests/fuzz/corpus/$name
        # Everything the runs found stays here, outside git, for the next run.
        local art=build/fuzz/artifacts/$name/ work=build/fuzz/corpus/$name
        mkdir -p "$art" "$corpus" "$work"
        local before
        before=$(find "$corpus" -type f | wc -l)
        local executed=0 crashes=0 start=$SECONDS round=0
        # A crash ends a libFuzzer run: start again for the time left, a few
        # times at most (the same bug tends to come back).
        while [ $((SECONDS - start)) -lt "$seconds" ] && [ "$crashes" -lt 5 ]; do
            round=$((round + 1))
            local log=$logs/$name.fuzz.$round.log
            "$bin" -max_total_time=$((seconds - (SECONDS - start))) -max_len="$(max_len "$name")" \
                -dict="tests/fuzz/dict/$name.dict" -timeout=10 -artifact_prefix="$art" \
                -print_final_stats=1 "$work" "$corpus" >"$log" 2>&1
            local rc=$?
            executed=$((executed + $(stat_of "$log" number_of_executed_units)))
            if [ "$rc" -ne 0 ]; then
                crashes=$((crashes + 1))
                echo "fuzz_$name: crash (exit $rc), log $log:"
                grep -E 'FUZZ_CHECK|runtime error|ERROR: |SUMMARY|Test unit written' "$log" | head -5 | sed 's/^/    /'
            fi
        done
        # The committed corpus stays small: the seeds, then the smallest
        # inputs (committed or new) that reach an edge the seeds do not (edges
        # only: hit counts would keep a hundred variants of each).
        local min
        min=$(mktemp -d)
        cp "$corpus"/seed-* "$min"/ 2>/dev/null
        if "$bin" -merge=1 -use_counters=0 -max_len="$(max_len "$name")" "$min" "$corpus" "$work" \
            >"$logs/$name.merge.log" 2>&1; then
            find "$corpus" -type f -delete
            cp "$min"/* "$corpus"/
        else
            echo "fuzz_$name: merge failed, log $logs/$name.merge.log"
        fi
        rm -rf "$min"
        total_crashes=$((total_crashes + crashes))
        report+=("$(printf 'fuzz_%-16s %9d inputs in %3d s   corpus %s (was %d files; %s)   crashes %d' \
            "$name" "$executed" $((SECONDS - start)) "$(corpus_desc "$corpus")" "$before" \
            "$(find "$work" -type f | wc -l) in $work" "$crashes")")
    done
    printf '%s\n' "${report[@]}"
    [ "$total_crashes" -eq 0 ] || echo "fuzz: crashing inputs in build/fuzz/artifacts/"
    [ "$total_crashes" -eq 0 ]
}

case $mode in
    test) run_test "$@" ;;
    fuzz) run_fuzz "$@" ;;
    *) echo "usage: tests/fuzz/run.sh test|fuzz SECONDS NAME..." >&2; exit 2 ;;
esac
