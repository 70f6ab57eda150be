#!/usr/bin/env bash
# The README's test suite with every Warp CPU kernel compiled for another instruction set: a second
# rounding of every trajectory on this machine, without a second machine.
#   bash bench/suite_other_codegen.sh [FLAGS] [pytest args...]
# FLAGS default to "-march=native -ffp-contract=fast": every a*b + c the kernels compute becomes one
# fused multiply-add, rounded once where Warp's own build (which does not contract) rounds twice,
# so each chaotic trajectory comes out different after a few taps.  (Warp's generic target, FLAGS
# "", gives the host's bits exactly: without contraction the instruction set does not change a
# result.)  The suite must still pass: a test
# may pin a trajectory only inside its predictability horizon or bitwise against the same
# machine's own run (tests/test_digests.py treats other flags as another CPU).  Tests marked
# same_build (pyproject.toml) are left out: they compare two kernels' bits, which a build that
# fuses across statements may fuse differently (Warp's CPU build and NVRTC keep them equal).  Every kernel
# variant compiles once for these flags (Warp's cache keys on them): expect 15-30 min on 2 cores
# the first time.  Run from the repository root with colsim installed (the README's test command).
set -u
flags=${1:--march=native -ffp-contract=fast}
shift || true
here=$(cd "$(dirname "$0")" && pwd)
export COLSIM_WARP_CPU_FLAGS="$flags"
export PYTHONPATH="$here/codegen${PYTHONPATH:+:$PYTHONPATH}"
python -c "import warp; print('Warp CPU kernels compiled with:', repr(warp.config.cpu_compiler_flags))"
exec python -m pytest -p no:cacheprovider -m "not same_build" "$@" tests
