#!/usr/bin/env bash
# The benchmark suite in one device call: install the carried wheels (benchmarks/device_setup.sh),
# then run every benchmark at GPU sizes, each bounded by `timeout`, its output unbuffered into $OUT
# (or benchmarks/out/ when $OUT is unset) so that a timed-out call still returns what it printed.
# Usage (device tool, carry .whl):  bash benchmarks/run_suite.sh [SECONDS_PER_BENCHMARK]
set -u
limit=${1:-240}
out=${OUT:-benchmarks/out}
mkdir -p "$out"
source benchmarks/device_setup.sh > "$out/setup.txt" 2>&1
export PYTHONUNBUFFERED=1
run() {  # name, command...
    local name=$1; shift
    timeout "$limit" "$@" --out "$out/results.jsonl" > "$out/$name.txt" 2>&1
    echo "$name: exit $?"; grep -v -i warp "$out/$name.txt" | tail -8
}
run ltc_step python3 benchmarks/ltc_step.py --batches 1024 16384 65536
run mjx_rover python3 benchmarks/mjx_closed_loop.py --robot rover --batch 1024 4096 16384
run mjx_arm python3 benchmarks/mjx_closed_loop.py --robot arm --batch 1024 4096 16384 --ticks 100 --repeats 2 --split
run compile_times python3 benchmarks/compile_times.py
run rollout_memory python3 benchmarks/rollout_memory.py
