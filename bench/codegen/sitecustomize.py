"""Compile every Warp CPU kernel of this Python process for another instruction set.

Put this folder on PYTHONPATH and set ``COLSIM_WARP_CPU_FLAGS`` (e.g. ``-march=native
-ffp-contract=fast``: every a·b + c fused into one FMA, rounded once where Warp's own build rounds
twice).  Python imports this
module at start-up, in the test process and in every ``colsim`` subprocess it starts, and sets
``warp.config.cpu_compiler_flags`` before any kernel is built.  Warp keys its kernel cache on the
flags, so the host's own kernels stay cached beside these.

Used by bench/suite_other_codegen.sh: the test suite run under a second rounding of every
trajectory, the check that no test asserts one chaotic trajectory's bits (issue 13).
"""

import os

_flags = os.environ.get("COLSIM_WARP_CPU_FLAGS")
if _flags is not None:
    import warp

    warp.config.cpu_compiler_flags = _flags
