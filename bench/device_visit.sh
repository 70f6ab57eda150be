#!/usr/bin/env bash
# One GPU-machine call that measures what issues 13 and 17 need, using the machine's CPU and its
# GPU at once. Run it from the repository root, with colsim and Warp importable:
#   bash bench/device_visit.sh OUT_DIR
# - in the background, on the machine's CPU with the GPU hidden, the test suite: a second CPU
#   model for issue 13. Set PYTEST_SECONDS to bound it (default 480).
# - in the foreground, issue 17's GPU cases (bench/gpu_shapes.sh), then the default run's ensemble
#   statistics on the machine's CPU and GPU in both precisions (bench/ensemble_portability.py).
# The suite needs the test extras. Packages the device image lacks can travel as wheels, unpacked
# on PYTHONPATH before this runs (see the device README); test files whose imports are missing
# are reported as collection errors, and the other files still run.
set -u
out=${1:?usage: device_visit.sh OUT_DIR}
mkdir -p "$out"
export PYTHONUNBUFFERED=1
grep -m1 "model name" /proc/cpuinfo; nproc
CUDA_VISIBLE_DEVICES= timeout "${PYTEST_SECONDS:-480}" python3 -m pytest -q -p no:cacheprovider --continue-on-collection-errors tests \
    > "$out/pytest_device_cpu.log" 2>&1 &
suite=$!
bash bench/gpu_shapes.sh "$out"
python3 bench/ensemble_portability.py run --device cpu --device cuda:0 -o "$out/ensemble_portability_device.json" \
    --notes "GPU machine of the device lease: its CPU and its GPU" 2>&1 | grep -v "^Module" | tail -8
wait "$suite"
echo "pytest exit code $?"
tail -30 "$out/pytest_device_cpu.log"
