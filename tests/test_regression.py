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


# ------------------------------------------------------------------ today's defaults (issue 35 item 1)
import hashlib  # noqa: E402

from ngcyto.version import MODEL_VERSION  # noqa: E402
from tests.regression.cases import SERIES  # noqa: E402
from tests.regression.defaults import FIXTURE_DIGESTS, SLOW, default_cases  # noqa: E402
from tests.regression.record import run_default_case, run_fit_case  # noqa: E402

DEFAULTS = json.loads((Path(__file__).parent / "regression" / "fixture-defaults.json").read_text())
# Today's defaults step adaptively: a run repeats to ~1e-11 (threaded assembly and PARDISO sum in varying order), but
# an error estimate that lands at the step controller's threshold can turn that into a different step sequence,
# measured at 8.4e-9 of the largest value (the trace case, depending on what ran first in the process).  1e-7 is
# far below what any change of the model moves (a tolerance, a formulation, a mesh: >= 1e-5).
DEFAULTS_RTOL = 1e-7
FIT_RTOL = 1e-6  # the fit's optimizer stops at its own tolerances: its estimates repeat to far better than this


def fixture_digest(data: dict) -> str:
    """SHA-256 of the recorded numbers (not of the commit they were recorded at)."""
    payload = {"cases": data["cases"], "fit": data["fit"]}
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def test_defaults_fixture_is_tied_to_the_model_version():
    """A re-recorded fixture (any number moved) needs a new MODEL_VERSION with its digest in FIXTURE_DIGESTS, so
    that sweeps recompute the points the change moved (their cache key carries the version)."""
    assert DEFAULTS["model_version"] == MODEL_VERSION, "the fixture was recorded under another MODEL_VERSION"
    assert FIXTURE_DIGESTS.get(MODEL_VERSION) == fixture_digest(DEFAULTS), \
        "fixture-defaults.json changed without a MODEL_VERSION bump (and a changelog line saying which number moved)"


def test_defaults_fixture_covers_every_case():
    assert sorted(DEFAULTS["cases"]) == sorted(default_cases())


def _compare(name: str, got: dict, want: dict, rtol: float = DEFAULTS_RTOL) -> None:
    assert sorted(got) == sorted(want), name
    for key, ref in want.items():
        ref, new = np.atleast_1d(np.asarray(ref, float)), np.atleast_1d(np.asarray(got[key], float))
        assert new.shape == ref.shape, f"{name}: {key}: {new.shape} steps, fixture {ref.shape}"
        scale = float(np.max(np.abs(ref)))
        # a nondimensional series below ZERO is round-off; an SI one (newtons: ~1e-12) is compared relatively
        zero = 0.0 if key not in SERIES else ZERO
        if scale <= zero:
            assert float(np.max(np.abs(new))) <= zero, f"{name}: {key} is no longer zero"
            continue
        err = float(np.max(np.abs(new - ref))) / scale
        assert err <= rtol, f"{name}: {key} differs by {err:.2e} of its largest value"


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n
                                  for n in sorted(default_cases())])
def test_defaults_unchanged(name):
    stored = DEFAULTS["cases"][name]
    assert default_cases()[name] == stored["scene"], "the case definition changed after the fixture was recorded"
    _compare(name, run_default_case(stored["scene"]), stored["values"])


def test_3d_fit_estimates_unchanged():
    stored = DEFAULTS["fit"]
    got = run_fit_case(stored["recording"])
    assert sorted(got) == sorted(stored["values"])
    for key, ref in stored["values"].items():
        if ref is None:
            assert got[key] is None, key
            continue
        assert got[key] == pytest.approx(ref, rel=FIT_RTOL, abs=1e-30), key
