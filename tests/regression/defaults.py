"""The second regression fixture (issue 35 item 1): what users run *today*, pinned before the constitutive,
protocol and 3D work changes the code.

The first fixture (:mod:`tests.regression.cases`) pins the 0.2 numerics (``LEGACY_DEFAULTS``).  These cases take
today's defaults — the five-field system (``formulation = "auto"``), adaptive steps with the exact-linear Maxwell
weight, graded layers, Nitsche walls, the isotropic network of an axisymmetric scene — and change only what a
case is about.  The two full default scenes (``Scene()`` and ``Scene(geometry="axisymmetric")``) run as shipped,
at the tight Newton tolerance of the first fixture (so a change of operation order moves a series by round-off,
not by the tolerance); the others on coarse meshes so that CI can afford them.  The last case pins a 3D fit's
estimates on a fixed synthetic recording (the shipped axisymmetric surrogate, no direct simulation).

``python -m tests.regression.record --defaults`` writes ``fixture-defaults.json``.  It is recorded once; a
re-recording needs a changelog line that says which number moved and why (and a bump of
:data:`ngcyto.version.MODEL_VERSION`, which the test ties to the fixture).
"""
from __future__ import annotations

TIGHT = dict(newton_rtol=1e-12, newton_atol=1e-13)
# coarse but today's numerics otherwise: the default layers, steps and formulation stay as they are
COARSE = dict(TIGHT, h_bead=0.1, h_far=10.0, hold_time=0.2)

#: the cases that run the shipped default meshes (tens of seconds each): in the slow tier
SLOW = ("default-planar", "default-axisymmetric")


def default_cases() -> dict[str, dict]:
    """Name → a scene as :meth:`ngcyto.Scene.from_dict` reads it (flat fields, optionally a ``physical`` table)."""
    return {
        "default-planar": dict(TIGHT),
        "default-axisymmetric": dict(TIGHT, geometry="axisymmetric"),
        "coarse-planar": dict(COARSE),
        "coarse-axisymmetric": dict(COARSE, geometry="axisymmetric", h_bead=0.2),
        "isotropic-planar": dict(COARSE, network="isotropic", network_quadrature=11),
        "brinkman-nitsche-layers": dict(COARSE, tau_vis=1e-3),  # δ = sqrt(τ_vis/τ_pe) = 0.03: rows are grown
        "mixed-darcy": dict(COARSE, darcy_flux="mixed"),
        "impermeable": dict(COARSE, tau_pe="inf"),
        "trace": dict(COARSE, loading="trace", trace=[[0.0, 0.0], [0.05, 0.06], [0.1, 0.1], [0.3, 0.1]],
                      trace_loading_end=0.1, hold_time=0.2),
        "physical-units": dict(TIGHT, h_bead=0.1, physical=dict(
            bead_diameter="1 um", speed="1 um/s", stiffness="100 Pa", t_ve="1 s", k="1e-14 m^4/(N s)",
            travel="100 nm", hold_time="0.2 s")),
    }


#: the fixed synthetic recording of the fit case: a = 1 µm, V = 1 µm/s, 100 nm, 2 s hold, 400 samples, seeded noise
FIT_CASE = dict(tau_ve=1.0, tau_pe=1.0, noise=0.02, seed=35, samples=400)

#: MODEL_VERSION → SHA-256 of fixture-defaults.json's numbers (tests/test_regression.py computes it): a new entry
#: with every re-recording, so that a changed fixture without a version bump fails
FIXTURE_DIGESTS: dict[int, str] = {
    1: "5eeb0a5ea6dc94aeeabf9f98b46f37e07625ed94bc6c8537f4f3f98cf67b9ad4",
    2: "d0884ad0abee0a23a217a301a492c36bdb7cf4480336c7802e84d9de92a331e4",  # the adaptive step size judges the force only (issue 35 item 3; CHANGELOG)
    3: "9188644d328e0bcabcc76d10ea1bb81106f7f6a7c48db357598bf989063c0522",  # the factorization kept across steps of equal Δt (issue 40; CHANGELOG)
}
