#!/usr/bin/env bash
# The issue-17 GPU visit in one call, from the repository root with colsim and Warp importable:
#   bash bench/gpu_shapes.sh OUT_DIR      (GPU_SHAPES_SECONDS, DIAGNOSTICS_SECONDS bound its two parts: 300, 100)
set -uo pipefail
out=$1
mkdir -p "$out"
export PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,clocks.max.sm,clocks.max.mem --format=csv
timeout "${GPU_SHAPES_SECONDS:-300}" python bench/gpu_shapes.py --out "$out" --target 0.5 2>&1 | grep -v "^Module "
timeout "${DIAGNOSTICS_SECONDS:-100}" python bench/diagnostics_cost.py --device cuda:0 --columns 1024 --target 0.3 --out "$out/diagnostics_cost_gpu.json" 2>&1 | grep -v "^Module "
python - "$out" <<'PY'
import json, sys
d = json.load(open(sys.argv[1] + "/gpu_shapes.json"))
print("card:", d["machine"].get("card"), "ceilings:", {k: f"{v:.3e}" for k, v in d["ceilings"].items()})
for r in d["rows"]:
    print(f"{r['case']:<48} {r['kernel']:<6} {str(r.get('chain_threads') or ''):>5} {r['rate']:10.3e}/s {r.get('bitwise_vs_thread', '')} {r.get('resources', '')}")
print("wave cli:", d.get("wave_cli", {}).get("seconds"), "s, rc", d.get("wave_cli", {}).get("returncode"))
PY
