"""The asserted convergence orders (tests/orders.py) are the ones the docs print."""
from pathlib import Path

from conftest import docs_tables
from orders import MARGIN, ORDERS

DOCS = Path(__file__).resolve().parent.parent / "docs"


def test_no_order_claims_a_theory_rate_its_measurement_does_not_reach():
    """A theory rate in the table is asserted (minus the margin), so it must be one the test measured."""
    short = {k: (r.measured, r.theory) for k, r in ORDERS.items() if r.theory is not None and
             r.measured < r.theory - MARGIN}
    assert not short, short


def test_the_docs_print_every_asserted_order():
    table = docs_tables().orders_table().splitlines()
    assert len(table) == 2 + len(ORDERS)
    for key, line in zip(ORDERS, table[2:]):
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[0] == key and float(cells[4]) == round(ORDERS[key].asserted, 2), line
    assert "{include} generated/orders.md" in (DOCS / "verification.md").read_text()
