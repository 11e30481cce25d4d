"""The scenes of the regression fixture (issue 18 item 1): every number the solver redesign must keep.

The seven Fig. 5 baselines and one scene per formulation, discretization, flow model, experiment,
viscoelastic arrangement, outer boundary and step control, all at coarse settings so that the whole set
runs in CI.  Newton is run to a tolerance far below the default (``newton_rtol`` 1e-12, ``newton_atol`` 1e-13, just above the round-off floor of the residual, ~2e-14 at these meshes) so that a change
of operation order (DOF numbering, form assembly) moves the result by round-off, not by the tolerance:
the test then compares at 1e-10 relative.

``python -m tests.regression.record`` writes ``fixture.json`` from the current code; it was recorded
once, before the redesign, and is not to be re-recorded to make a test pass.
"""
from __future__ import annotations

from importlib import resources

COARSE = dict(h_bead=0.2, h_far=10.0, hold_time=0.5, newton_rtol=1e-12, newton_atol=1e-13)


def _baseline(regime: str) -> dict:
    import tomllib

    # the fields the shipped scene file sets, flat (its tables are the scene's groups)
    text = (resources.files("ngcyto") / "scenes" / f"regime-{regime}.toml").read_text()
    fields = {k: v for table in tomllib.loads(text).values() for k, v in table.items()}
    fields.update(COARSE)
    if regime == "I":  # relaxes at once: a short hold at the scene's own step
        fields.update(dt=2e-3, hold_time=0.2)
    return fields


def cases() -> dict[str, dict]:
    """Name → flat scene fields."""
    out = {f"baseline-{r}": _baseline(r) for r in ("I", "II", "III", "IV", "V", "VI", "VII")}
    short = dict(COARSE, hold_time=0.2, hold_dt_growth=1.3)
    out.update({
        "impermeable": dict(short, tau_pe=float("inf"), tau_ve=1.0),
        "p1-stabilized": dict(short, discretization="p1-stabilized"),
        "seven-field-p1": dict(short, formulation="seven-field", discretization="p1-stabilized"),
        "seven-field-th": dict(short, formulation="seven-field"),
        "five-field": dict(short, formulation="five-field"),
        "brinkman-th": dict(short, tau_vis=1e-3),
        "brinkman-mini": dict(short, tau_vis=1e-3, discretization="p1-stabilized"),
        "sls": dict(short, viscoelastic_arrangement="sls"),
        "traction-free": dict(short, outer_boundary="traction-free"),
        "full-domain": dict(short, symmetric=False, domain_size=20.0, h_far=4.0),
        "adaptive": dict(COARSE, dt="adaptive", viscoelastic_weight="exact-linear", dt_tolerance=3e-3),
        "confined-compression": dict(COARSE, experiment="confined-compression", h_bead=0.1, hold_time=0.3,
                                     tau_pe=0.1, tau_ve=float("inf")),
        "compression-five-field": dict(COARSE, experiment="confined-compression", h_bead=0.1, hold_time=0.3,
                                       tau_pe=0.1, tau_ve=float("inf"), formulation="five-field"),
    })
    return out


# the time series compared (those a case has)
SERIES = ("time", "force", "force_skeleton", "force_pore", "force_reaction", "force_viscous", "settlement")
