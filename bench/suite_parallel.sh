#!/usr/bin/env bash
# The test suite split by file over K pytest processes at once, for a many-core machine without
# pytest-xdist (the GPU machine: its first run compiles every kernel variant, which one process
# would take 15 minutes over).
#   bash bench/suite_parallel.sh K OUT_DIR [pytest args...]
# Files go to the K groups largest first, each to the group with the fewest bytes so far.  Each
# group writes OUT_DIR/pytest_<i>.log; the script prints every group's last line and every failure,
# and exits non-zero if a group failed.  Set SUITE_SECONDS to bound each group (default: no bound).
# Tests are independent of their order and of each other's files (tmp_path only), and Warp's
# kernel cache takes concurrent builds, so the groups need nothing shared.
set -u
k=${1:?usage: suite_parallel.sh K OUT_DIR [pytest args...]}
out=${2:?usage: suite_parallel.sh K OUT_DIR [pytest args...]}
shift 2
py=${PYTHON:-python3}
mkdir -p "$out"
"$py" - "$k" > "$out/groups.txt" <<'PY'
import pathlib, sys
k = int(sys.argv[1])
files = sorted(pathlib.Path("tests").glob("test_*.py"), key=lambda p: (-p.stat().st_size, p.name))
groups, load = [[] for _ in range(k)], [0] * k
for f in files:
    i = load.index(min(load))
    groups[i].append(str(f))
    load[i] += f.stat().st_size
print("\n".join(" ".join(g) for g in groups if g))
PY
pids=()
i=0
while read -r files; do
    # shellcheck disable=SC2086  # one word per file
    ${SUITE_SECONDS:+timeout "$SUITE_SECONDS"} "$py" -m pytest -p no:cacheprovider "$@" $files > "$out/pytest_$i.log" 2>&1 &
    pids+=($!)
    i=$((i + 1))
done < "$out/groups.txt"
rc=0
for p in "${pids[@]}"; do
    wait "$p" || rc=$?
done
for f in "$out"/pytest_*.log; do
    echo "$(basename "$f"): $(grep -E "passed|failed|error|deselected|no tests ran" "$f" | tail -1)"
done
grep -h -E "^(FAILED|ERROR) " "$out"/pytest_*.log
echo "suite exit code $rc"
exit "$rc"
