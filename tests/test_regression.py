"""The regression fixture (issue 18 item 1): the solver gives the numbers it gave before the redesign.

``tests/regression/fixture.json`` was recorded by ``python -m tests.regression.record`` at the commit it
names, before the solver was cut into pieces; every case of :mod:`tests.regression.cases` is run again
and each time series must agree to 1e-10 of its largest magnitude (Newton is run to round-off there, so a
change of DOF numbering or assembly order moves the result far less than that).
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from tests.regression.cases import cases
from tests.regression.record import run_case

FIXTURE = json.loads((Path(__file__).parent / "regression" / "fixture.json").read_text())
RTOL = 1e-10
# below this a series is round-off (forces of the bead pull are ~1e-2, settlements ~1e-4)
ZERO = 1e-11


def test_fixture_covers_every_case():
    assert sorted(FIXTURE["cases"]) == sorted(cases())


@pytest.mark.parametrize("name", sorted(cases()))
def test_numbers_unchanged(name):
    stored = FIXTURE["cases"][name]
    fields = cases()[name]
    assert {k: (str(v) if isinstance(v, float) and math.isinf(v) else v) for k, v in fields.items()} \
        == stored["fields"], "the case definition changed after the fixture was recorded"
    got, want = run_case(fields), stored["values"]
    assert sorted(got) == sorted(want)
    for key, ref in want.items():
        if ref is None:
            assert got[key] is None, key
            continue
        ref, new = np.atleast_1d(np.asarray(ref, float)), np.atleast_1d(np.asarray(got[key], float))
        assert new.shape == ref.shape, f"{key}: {new.shape} steps, fixture {ref.shape}"
        scale = float(np.max(np.abs(ref)))
        if scale < ZERO:  # a series that is zero up to round-off (the traction-free force) stays zero
            assert float(np.max(np.abs(new))) < ZERO, f"{name}: {key} is no longer zero"
            continue
        err = float(np.max(np.abs(new - ref))) / scale
        assert err <= RTOL, f"{name}: {key} differs by {err:.2e} of its largest value"
