#!/usr/bin/env bash
# One GPU-machine call that measures what issues 13 and 17 need, using the machine's CPU and its
# GPU at once. Run it from the repository root, with colsim and Warp importable:
#   bash bench/device_visit.sh OUT_DIR
# - in the background, on the machine's CPU with the GPU hidden (a second CPU model, issue 13):
#   * the test suite split over SUITE_GROUPS pytest processes (bench/suite_parallel.sh, default 8),
#     each bounded by SUITE_SECONDS (default 480);
#   * tests/digests/make_digests.py --check: is every trajectory of the digest cases bitwise the
#     one this project's CPU computed?  (Bounded by DIGESTS_SECONDS, default 480.)
# - in the foreground, issue 17's GPU cases (bench/gpu_shapes.sh), then the default run's ensemble
#   statistics on the machine's CPU and GPU in both precisions (bench/ensemble_portability.py).
# The CPU parts need Warp's CPU compiler (warp-clang.so) on the GPU machine: bring Warp there with
# bench/warp_device_parts.sh (three parts), not with a CUDA-only build.  The suite needs the test
# extras: packages the device image lacks can travel as wheels, unpacked on PYTHONPATH before this
# runs (see the device README); test files whose imports are missing are reported as collection
# errors, and the other files still run.
set -u
out=${1:?usage: device_visit.sh OUT_DIR}
mkdir -p "$out"
export PYTHONUNBUFFERED=1
grep -m1 "model name" /proc/cpuinfo; nproc
CUDA_VISIBLE_DEVICES= SUITE_SECONDS=${SUITE_SECONDS:-480} bash bench/suite_parallel.sh "${SUITE_GROUPS:-8}" "$out/suite" \
    > "$out/suite.log" 2>&1 &
suite=$!
CUDA_VISIBLE_DEVICES= timeout "${DIGESTS_SECONDS:-480}" python3 tests/digests/make_digests.py --check \
    > "$out/digests_device_cpu.log" 2>&1 &
digests=$!
bash bench/gpu_shapes.sh "$out"
python3 bench/ensemble_portability.py run --device cpu --device cuda:0 -o "$out/ensemble_portability_device.json" \
    --notes "GPU machine of the device lease: its CPU and its GPU" 2>&1 | grep -v "^Module" | tail -8
wait "$digests"
echo "digest check exit code $? (1: some digest differs, 124: out of time)"
grep -v "^Module" "$out/digests_device_cpu.log" | grep -c "bitwise equal" | sed 's/^/digest runs bitwise equal: /'
grep -v "^Module" "$out/digests_device_cpu.log" | grep -c "DIFFERS" | sed 's/^/digest runs that differ: /'
grep -v "^Module" "$out/digests_device_cpu.log" | tail -3
wait "$suite"
echo "suite exit code $?"
cat "$out/suite.log"
