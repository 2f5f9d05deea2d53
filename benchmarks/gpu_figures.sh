#!/usr/bin/env bash
# The speed figures of issues 20 and 19 that need a GPU, in one 10-minute device call (the training
# calls are rover_gpu.sh and arm_gpu.sh). Usage, in one device call:
#   source benchmarks/device_setup.sh && SEEDS="7321 ... 7330" bash benchmarks/gpu_figures.sh
# 1. the legacy closed loop, XLA beside the fused Pallas kernel, batch 262,144 (issue 20, item 1);
# 2. the fused kernel's costs against XLA's on this card: opt_1, npark, 4,096 random particles;
# 3. the legacy parking search from random weights on SEEDS (never used for tuning), 4 s each;
# 4. the arm's bare MJX physics, pad spheres beside the box contacts, batch 4096 (issue 19, item 3);
# 5. the arm's closed loop against bare MJX at batch 4096.
# Every JSON line goes to $OUT/results.jsonl (append it to benchmarks/results.jsonl afterwards).
set -uo pipefail
SEEDS=${SEEDS:?the legacy search seeds, never used for tuning}
R="$OUT/results.jsonl"
step() { echo "== $1 ($(date +%T))"; }
step "legacy closed loop, batch 262144"
timeout 130 python3 -u benchmarks/legacy_closed_loop.py --batch 262144 --chunk 0 --devices 1 \
  --repeats 3 --out "$R" 2>&1 | grep -v warp | tail -6
step "fused against XLA, batch 4096"
timeout 80 python3 -u benchmarks/legacy_fused_agreement.py --batch 4096 --out "$R" 2>&1 \
  | grep -v warp | tail -6
step "legacy parking search, seeds $SEEDS"
# shellcheck disable=SC2086
timeout 170 python3 -u benchmarks/legacy_parking.py --seeds $SEEDS --limit-s 4 --out "$R" 2>&1 \
  | grep -v warp | tail -14
step "arm bare physics, batch 4096"
timeout 100 python3 -u benchmarks/arm_physics.py --batch 4096 --ticks 50 --repeats 2 --out "$R" \
  2>&1 | grep -v warp | tail -3
step "arm closed loop, batch 4096"
timeout 90 python3 -u benchmarks/mjx_closed_loop.py --robot arm --batch 4096 --ticks 100 \
  --repeats 2 --out "$R" 2>&1 | grep -v warp | tail -3
step done
