"""Each Fig. 5 baseline scene gets its regime label and its qualitative signature (coarse meshes)."""
from importlib import resources

import pytest

from ngcyto import Scene, simulate
from ngcyto.analysis import classify

COARSE = dict(h_bead=0.2, h_far=10.0, hold_time=0.5)


def run(regime, **taus):
    s = Scene.from_toml(resources.files("ngcyto") / "scenes" / f"regime-{regime}.toml").replace(**COARSE, **taus)
    if regime == "I":
        s = s.replace(dt=2e-3, hold_time=0.2)  # relaxes at once; Δt = 2 τ_ve with the exact-linear weight
    return classify(simulate(s, compile="fast", diagnostics=True))


@pytest.fixture(scope="module")
def baselines():
    return {reg: run(reg) for reg in ("I", "II", "III", "IV", "V", "VI", "VII")}


@pytest.mark.slow  # the seven shipped scenes at the default numerics: ~30 s
@pytest.mark.parametrize("regime", ["I", "II", "III", "IV", "V", "VI", "VII"])
def test_baseline_gets_its_label(baselines, regime):
    label, sig = baselines[regime]
    assert label == regime, sig


@pytest.mark.slow  # the seven shipped scenes at the default numerics (shared fixture): ~25 s
def test_qualitative_signatures(baselines):
    sig = {k: v[1] for k, v in baselines.items()}
    # I: E_A ≈ 0 and relaxes almost at once
    assert sig["I"]["apparent_modulus"] < 0.01 * sig["III"]["apparent_modulus"]
    # (what remains is the elastic pore-fluid energy Ψ_fl stored by the pointwise J − 1 error of the
    # weakly incompressible discretization: 10 % of F at h_bead = 0.2, 2.6 % at h_bead = 0.1)
    assert sig["I"]["fraction_relaxed"] > 0.85
    # II, III, IV, V: linear loading
    for r in ("II", "III", "IV", "V"):
        assert sig[r]["loading_linearity"] > 0.99
    # III does not relax; IV relaxes through the pore force while the skeleton force stays
    assert sig["III"]["fraction_relaxed"] < 0.05
    assert sig["IV"]["pore_relaxed"] > 3 * sig["IV"]["skeleton_relaxed"]
    # V relaxes faster than II or IV alone
    assert sig["V"]["fraction_relaxed"] > max(sig["II"]["fraction_relaxed"], sig["IV"]["fraction_relaxed"])
    # VI, VII: much lower E_A and p_pore ≈ 0
    for r, ref in (("VI", "III"), ("VII", "II")):
        assert sig[r]["apparent_modulus"] < 0.3 * sig[ref]["apparent_modulus"]
        assert sig[r]["pore_pressure_ratio"] < 0.05
    assert sig["VII"]["skeleton_relaxed"] > sig["VI"]["skeleton_relaxed"]


# Points deep inside the straight-line regions of the planar default diagram (docs/performance.md, the converged
# 20 × 20 diagram: τ_ve = 2.7e-3 and 6.9, τ_pe = 8.0e-3 and 326), each at least one decade from every line and none
# of them a Fig. 5 baseline (the scenes the label thresholds were set on).  Two per region.
HELD_OUT = {"I": [(2e-4, 30.0), (2e-4, 1e-3)], "II": [(0.05, 1e4), (0.3, 5e4)], "III": [(500.0, 1e4), (2e3, 5e4)],
            "IV": [(500.0, 0.3), (2e3, 5.0)], "V": [(0.05, 0.3), (0.3, 5.0)], "VI": [(500.0, 3e-4), (2e3, 1e-5)],
            "VII": [(0.05, 3e-4), (0.3, 1e-5)]}
#: the agreement measured on the points above (docs/verification.md "Regime labels on held-out points"): 12 of 14 —
#: (2e3, 5) and (0.3, 5) read as undrained (II): at τ_pe = 5 the pore pressure has not relaxed in the coarse runs'
#: hold of 0.5 (the label reads the hold; the lines read E_A's gradients)
HELD_OUT_AGREEMENT = 12 / 14


@pytest.mark.slow  # fourteen coarse runs: ~3 min
def test_labels_agree_with_the_regions_on_points_they_were_not_tuned_on():
    agree, rows = 0, []
    for region, points in HELD_OUT.items():
        for tau_ve, tau_pe in points:
            # the numerics of that region's baseline scene (regime I: steps of a few τ_ve, exact-linear weight)
            label, _ = run(region, tau_ve=tau_ve, tau_pe=tau_pe)
            agree += label == region
            rows.append((region, tau_ve, tau_pe, label))
    rate = agree / sum(len(p) for p in HELD_OUT.values())
    print("held-out labels (region, tau_ve, tau_pe, label):", rows, f"agreement {rate:.0%}")
    assert rate >= HELD_OUT_AGREEMENT - 1e-12, rows
