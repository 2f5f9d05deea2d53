#!/usr/bin/env bash
# The benchmark suite in one device call: install the carried wheels (benchmarks/device_setup.sh),
# then run the named benchmarks (default: all) at GPU sizes, each bounded by `timeout`, its output
# unbuffered into $OUT (or benchmarks/out/ when $OUT is unset) so that a timed-out call still
# returns what it printed, and every record appended to $OUT/results.jsonl as it is measured.
# Usage (device tool, carry .whl):  bash benchmarks/run_suite.sh [SECONDS_EACH [NAME ...]]
# Names: ltc_step legacy mjx_rover mjx_arm compile_times rollout_memory
set -u
limit=${1:-240}
shift || true
names=${*:-ltc_step legacy mjx_rover mjx_arm compile_times rollout_memory}
out=${OUT:-benchmarks/out}
mkdir -p "$out"
source benchmarks/device_setup.sh > "$out/setup.txt" 2>&1
export PYTHONUNBUFFERED=1
run() {  # name, command...
    local name=$1; shift
    local t0=$SECONDS
    timeout "$limit" "$@" --out "$out/results.jsonl" > "$out/$name.txt" 2>&1
    echo "$name: exit $? after $((SECONDS - t0)) s"; grep -v -i warp "$out/$name.txt" | tail -12
}
for name in $names; do
    case $name in
    ltc_step) run ltc_step python3 -u benchmarks/ltc_step.py --batch 1 4096 65536 1048576 \
        --network opt_1 do39 --impl sparse dense ncps fused fused_per_neuron sparse_per_neuron ;;
    legacy) run legacy python3 -u benchmarks/legacy_closed_loop.py --batch 4096 65536 262144 \
        --chunk 0 ;;
    mjx_rover) run mjx_rover python3 -u benchmarks/mjx_closed_loop.py --robot rover \
        --batch 1024 4096 16384 ;;
    mjx_arm) run mjx_arm python3 -u benchmarks/mjx_closed_loop.py --robot arm --batch 4096 \
        --ticks 100 --repeats 2 --split ;;
    compile_times) run compile_times python3 -u benchmarks/compile_times.py ;;
    rollout_memory) run rollout_memory python3 -u benchmarks/rollout_memory.py ;;
    *) echo "unknown benchmark $name" ;;
    esac
done
