"""Each Fig. 5 baseline scene gets its regime label and its qualitative signature (coarse meshes)."""
from importlib import resources

import pytest

from ngcyto import Scene, simulate
from ngcyto.analysis import classify

COARSE = dict(h_bead=0.2, h_far=10.0, hold_time=0.5)


def run(regime):
    s = Scene.from_toml(resources.files("ngcyto") / "scenes" / f"regime-{regime}.toml").replace(**COARSE)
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
