"""Convergence orders: what each order test measured, what theory predicts, what it asserts (issue 35 item 2).

Every order test of the suite looks its quantity up here and asserts the order it observes to be at least the
measured one minus ``MARGIN``, and at least the theoretical one minus ``MARGIN`` where the docs claim a rate.  A
rate that drops by more than the margin fails, whatever the theory allows.  docs/verification.md "Convergence
orders" prints this table; ``tests/test_orders.py`` checks that every row there is the row here.

``measured`` is the order the test observed when it was recorded (the same meshes and steps: the numerics
repeat to round-off), recorded again only with a changelog line that says which order moved and why.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

MARGIN = 0.15


@dataclass(frozen=True)
class Order:
    """One asserted convergence order: ``refined`` names the meshes or steps it is observed on."""

    measured: float
    refined: str
    theory: float | None = None

    @property
    def asserted(self) -> float:
        """The bound the test asserts: the measured order (or the theory's, if higher) minus ``MARGIN``."""
        return max(self.measured, -math.inf if self.theory is None else self.theory) - MARGIN


def _rows(prefix: str, refined: str, names, measured, theory):
    return {f"{prefix}: {n}": Order(m, refined, t) for n, m, t in zip(names, measured, theory)}


MMS_FIELDS = ("u L2", "u H1", "p L2")
BRINKMAN_FIELDS = ("u L2", "w L2", "w H1", "p L2")
TERZAGHI_FIELDS = ("settlement", "pore pressure")
BREAKAGE = "h_bead 0.2, 0.1, 0.05 (differences)"
TERZAGHI = "h 0.2, 0.1, 0.05 (dt 0.04, 0.01, 0.0025)"

ORDERS: dict[str, Order] = {
    # tests/test_mms.py — P2/P1 with a diffusion-type pressure equation: u L2 capped at 2 by the P1 pressure
    **_rows("mms taylor-hood", "h 0.25, 0.125, 0.0625", MMS_FIELDS, (2.60, 2.32, 2.27), (2.0, 2.0, 2.0)),
    **_rows("mms p1-stabilized", "h 0.125, 0.0625, 0.03125", MMS_FIELDS, (2.06, 1.04, 2.14), (2.0, 1.0, 2.0)),
    # tests/test_axisymmetric.py — the planar orders on the meridian square
    **_rows("axisymmetric mms taylor-hood", "h 0.5, 0.25, 0.125", MMS_FIELDS, (2.45, 2.06, 2.13), (2.0, 2.0, 2.0)),
    **_rows("axisymmetric mms p1-stabilized", "h 0.25, 0.125, 0.0625", MMS_FIELDS, (2.04, 1.00, 2.02),
            (2.0, 1.0, 2.0)),
    # tests/test_brinkman.py — P2 w in L2: 3; u and p capped at 2 as in the Darcy solution
    "brinkman channel strong: w L2": Order(2.90, "h 0.2, 0.1, 0.05", 3.0),
    # Nitsche's walls: 2.81, short of the 3 its symmetric form allows by more than the margin — not claimed
    "brinkman channel nitsche: w L2": Order(2.81, "h 0.2, 0.1, 0.05"),
    **_rows("brinkman mms strong reduced", "h 0.25, 0.125, 0.0625", BRINKMAN_FIELDS, (3.55, 3.45, 2.70, 2.52),
            (2.0, 3.0, 2.0, 2.0)),
    **_rows("brinkman mms nitsche reduced", "h 0.25, 0.125, 0.0625", BRINKMAN_FIELDS, (3.55, 3.46, 2.68, 2.51),
            (2.0, 3.0, 2.0, 2.0)),
    **_rows("brinkman mms nitsche five-field", "h 0.25, 0.125, 0.0625", BRINKMAN_FIELDS, (3.54, 3.46, 2.68, 2.51),
            (2.0, 3.0, 2.0, 2.0)),
    # tests/test_viscoelastic.py — the Maxwell update against Eq. 24, in Δt
    "maxwell update, paper weight: stress": Order(2.00, "dt 0.02, 0.01, 0.005", 2.0),
    "maxwell update, exact-linear weight: stress": Order(2.00, "dt 0.02, 0.01, 0.005", 2.0),
    "two maxwell branches: stress": Order(1.98, "dt 0.02, 0.01, 0.005", 2.0),
    # tests/test_creep.py, tests/test_protocols.py — in Δt
    "sls creep, axisymmetric: displacement": Order(1.54, "dt 0.004, 0.002, 0.001"),
    "two cycles: energy imbalance": Order(2.00, "dt A/10, A/20, A/40", 2.0),
    # tests/test_bead.py — P1-stabilized against Taylor–Hood: first order in the pressure
    "bead p1 against taylor-hood: E_A": Order(1.11, "h_bead 0.2, 0.1, 0.05", 1.0),
    # tests/test_formulations.py — the volume-change systems' E_A against the reduced form's on the bead pull
    "bead seven-field against reduced: E_A": Order(1.86, "h_bead 0.1, 0.07, 0.05"),
    "bead five-field against reduced: E_A": Order(1.37, "h_bead 0.1, 0.07, 0.05"),
    # tests/test_indentation.py — differences of successive meshes (h 0.05 … 0.00625)
    "flat punch, undrained: force differences": Order(1.58, "h_bead 0.05, 0.025, 0.0125, 0.00625", 1.0),
    # tests/test_damage.py — log2 of the ratio of the two successive differences (pre-asymptotic above 2: the
    # coarsest mesh resolves the broken zone worst)
    "breakage pull: force at the ramp's end": Order(2.32, BREAKAGE),
    "breakage pull: force at the hold's end": Order(7.11, BREAKAGE),
    "breakage pull: dissipated energy": Order(4.91, BREAKAGE),
    # tests/test_terzaghi.py, tests/test_formulations.py — h and Δt refined together (Δt ∝ h²): the settlement
    # (an integral of the strain) at about first order, the pore pressure at 2.5 (pre-asymptotic: the step load's
    # initial boundary layer is resolved better on each mesh)
    **_rows("terzaghi primal", TERZAGHI, TERZAGHI_FIELDS, (1.24, 2.50), (None, None)),
    **_rows("terzaghi mixed", TERZAGHI, TERZAGHI_FIELDS, (1.20, 2.46), (None, None)),
    **_rows("terzaghi seven-field taylor-hood", TERZAGHI, TERZAGHI_FIELDS, (0.78, 2.51), (None, None)),
    **_rows("terzaghi seven-field p1-stabilized", TERZAGHI, TERZAGHI_FIELDS, (0.74, 2.53), (None, None)),
    **_rows("terzaghi five-field taylor-hood", TERZAGHI, TERZAGHI_FIELDS, (1.24, 2.50), (None, None)),
}


def assert_order(key: str, observed: float) -> None:
    """Assert ``observed`` ≥ ``ORDERS[key].asserted`` (printed, so a ``-s`` run records what it measured)."""
    row = ORDERS[key]
    print(f"ORDER {key}: observed {observed:.3f}, measured {row.measured:.2f}, asserted {row.asserted:.2f}")
    assert observed >= row.asserted, (f"{key}: order {observed:.2f} below {row.asserted:.2f} (measured "
                                      f"{row.measured:.2f}{'' if row.theory is None else f', theory {row.theory:g}'}"
                                      f", margin {MARGIN})")
