"""The engine computes today what it computed when tests/digests/digests.json was written: every
series, summary, Poincaré array and final state of every example, the default scene, every preset
at quick size, the wave and drop studies, the lanes-vs-thread cases (both kernels) and every
diagnostic at once on the one-thread kernel, float32 and
float64 on the CPU (tests/digests/make_digests.py says how each case is shrunk).

Bitwise only on the machine that wrote the digests: another CPU model may round differently (in
its math library; Warp's own CPU arithmetic does not depend on the instruction set,
docs/ensembles.md).  The CPU model is recorded with the digests (with the Warp CPU flags of
bench/suite_other_codegen.sh, which counts as another model); on another model this test compares, for float64 only, the first tenth of every series of
the first columns (the digest file's probes) with a relative tolerance of 1e-6 — these runs are a
tap or less long and those samples lie well inside the predictability horizon of the columns, so
only rounding differences, not chaos, can separate two CPUs there.  Except a settled start: it is
the end of a run that let the column fall and come to rest (10 s for the dilation presets), far
past the horizon, and another rounding settles it into another rest state (its free space moved
by 3·10⁻⁴ of itself under bench/suite_other_codegen.sh); there only the probes' shapes and
finite values compare.

Cost: the runs take a few seconds once Warp's kernel cache holds their kernels; after a change of
kernel source the first run compiles 76 variants (about two minutes on the 2-core CI machine).
Regenerate the digests (python tests/digests/make_digests.py) only for a change meant to alter
results, and say so in the commit.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from digests.make_digests import DIGESTS, PRECISIONS, arrays_of, cases, cpu_model, probe, run_case, _sha

RECORD = json.loads(DIGESTS.read_text())
SAME_CPU = RECORD["cpu_model"] == cpu_model()
CASES = list(cases())


def test_the_digests_cover_every_case_and_precision():
    expected = {f"{name} [{p}]" for name, _, _ in CASES for p in PRECISIONS}
    assert set(RECORD["cases"]) == expected
    kinds = {name.split(" ")[0] for name, _, _ in CASES}
    assert kinds == {"example", "scene", "preset", "study", "lanes-vs-thread", "diagnostics"}
    assert {entry["kernel"] for entry in RECORD["cases"].values()} == {"thread", "lanes"}


@pytest.mark.parametrize("name, make, kwargs", CASES, ids=[name for name, _, _ in CASES])
def test_results_match_the_recorded_digests(name, make, kwargs):
    for precision in PRECISIONS:
        expected = RECORD["cases"][f"{name} [{precision}]"]
        result = run_case(make, kwargs, precision)
        assert result.info.kernel == expected["kernel"]
        if SAME_CPU:
            got = {key: _sha(values) for key, values in arrays_of(result).items()}
            assert sorted(got) == sorted(expected["digests"]), f"{name} [{precision}]: other arrays"
            changed = [key for key in got if got[key] != expected["digests"][key]]
            assert not changed, f"{name} [{precision}]: {changed} differ bitwise from the recorded digests"
        elif precision == "float64":
            got = probe(result)
            assert sorted(got) == sorted(expected["probe"])
            settled = result.scene.initial.state == "settled"
            for key, rows in expected["probe"].items():
                want = np.array(rows, dtype=float)
                have = np.array(got[key], dtype=float)
                if settled:  # the start is the end of a settling run, past the horizon: its shape only
                    assert have.shape == want.shape and np.array_equal(np.isfinite(have), np.isfinite(want)), f"{name}: series {key}"
                    continue
                np.testing.assert_allclose(have, want, rtol=1e-6, atol=1e-12 * max(1.0, np.nanmax(np.abs(want), initial=0.0)),
                                           equal_nan=True, err_msg=f"{name}: series {key} (other CPU: tolerance)")
