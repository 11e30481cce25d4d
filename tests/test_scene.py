"""Scene validation, TOML round trip and the shipped scene files."""
import math
from importlib import resources

import pytest

from conftest import docs_tables
from ngcyto import Scene
from ngcyto.scene import LEGACY_DEFAULTS

BAD = [
    ("tau_ve", 0.0), ("tau_ve", -1.0), ("tau_ve", math.nan), ("tau_pe", 0.0), ("tau_pe", -math.inf),
    ("theta_ve", -0.1), ("theta_ve", math.inf), ("alpha", 0.99), ("alpha", math.nan), ("h_over_r", 0.0),
    ("h_over_r", -1.0), ("phi0", 0.0), ("phi0", 1.0), ("phi0", 1.5), ("domain_size", 3.0), ("displacement", 0.0),
    ("hold_time", -1.0), ("alpha_s", -0.1), ("h_bead", 0.0), ("h_far", -1.0), ("alpha_cfl", 0.0),
    ("dt", -0.01), ("dt", 0.0), ("dt", "adaptive-ish"), ("newton_max_iterations", 2.5),
    ("discretization", "p2"), ("viscoelastic_arrangement", "kelvin"), ("outer_boundary", "free"),
    ("time_integrator", "rk4"), ("isochoric_split", "none"), ("viscoelastic_weight", "x"),
    ("stabilization_modulus", "mu"), ("symmetric", "yes"), ("tau_ve", "1.0"), ("alpha", True),
    ("layer_refinement", -0.1), ("layer_refinement", math.inf),
    ("quadrature_degree", 2), ("quadrature_degree", 5), ("quadrature_degree", 14), ("quadrature_degree", "4"),
    ("quadrature_degree", 4.5),
]


@pytest.mark.parametrize("name,value", BAD)
def test_invalid_field_raises_named_error(name, value):
    with pytest.raises(ValueError) as info:
        Scene(**{name: value})
    assert name in str(info.value)


def test_h_bead_above_h_far_is_rejected():
    with pytest.raises(ValueError, match="h_bead"):
        Scene(h_bead=0.5, h_far=0.2)


def test_maxwell_needs_a_maxwell_branch():
    with pytest.raises(ValueError, match="theta_ve"):
        Scene(theta_ve=0.0)
    Scene(theta_ve=0.0, viscoelastic_arrangement="sls")  # a purely hyperelastic skeleton is fine


def test_infinite_timescales_are_valid():
    s = Scene(tau_ve=math.inf, tau_pe=math.inf)
    assert not s.has_history and not s.has_fluid_flow
    assert Scene(theta_ve=0.0, viscoelastic_arrangement="sls").has_history is False


def test_defaults_are_the_papers():
    s = Scene()
    assert (s.tau_ve, s.tau_pe, s.theta_ve, s.alpha, s.phi0, s.domain_size, s.displacement) == \
        (1.0, 1.0, 0.835, 1.012, 0.8, 100.0, 0.1)
    assert s.h_over_r == 0.077 and s.hold_time == 1.0 and s.symmetric and s.outer_boundary == "clamped"


def test_paper_time_step_rule():
    s = Scene(tau_ve=1e-2, dt="paper")
    assert s.time_step(0.05) == pytest.approx(1e-4)
    assert Scene(tau_ve=200.0, alpha_cfl=0.5, dt="paper").time_step(0.05) == pytest.approx(0.025)
    assert Scene(dt=0.003).time_step(0.05) == 0.003


def test_toml_round_trip(tmp_path):
    s = Scene(tau_ve=math.inf, tau_pe=2.5, discretization="p1-stabilized", output_times=(0.05,), dt=0.01)
    s.to_toml(tmp_path / "s.toml")
    assert Scene.from_toml(tmp_path / "s.toml") == s


def test_unknown_toml_key_rejected(tmp_path):
    (tmp_path / "bad.toml").write_text("[scene]\ntau_ve = 1.0\ntau_vee = 2.0\n")
    with pytest.raises(ValueError, match="tau_vee"):
        Scene.from_toml(tmp_path / "bad.toml")


def test_wrong_type_in_toml_rejected(tmp_path):
    (tmp_path / "bad.toml").write_text('[scene]\nalpha = "1.01"\n')
    with pytest.raises(ValueError, match="alpha"):
        Scene.from_toml(tmp_path / "bad.toml")


REGIMES = {"I": (1e-3, 5e3), "II": (1.0, 5e3), "III": (200.0, 5e3), "IV": (200.0, 1.0), "V": (1.0, 1.0),
           "VI": (200.0, 1e-4), "VII": (1.0, 1e-4)}


@pytest.mark.parametrize("regime", list(REGIMES))
def test_shipped_baseline_scenes_parse_with_fig5_parameters(regime):
    s = Scene.from_toml(resources.files("ngcyto") / "scenes" / f"regime-{regime}.toml")
    assert (s.tau_ve, s.tau_pe) == REGIMES[regime]


def test_toml_round_trip_with_and_without_tau_vis(tmp_path):
    for s in (Scene(tau_vis=1e-5), Scene()):
        s.to_toml(tmp_path / "s.toml")
        assert Scene.from_toml(tmp_path / "s.toml") == s
    assert "tau_vis" not in Scene().to_toml()  # None (Darcy) is written by omission


def test_quality_presets_expand_and_explicit_fields_win():
    from ngcyto.scene import QUALITY_PRESETS

    s = Scene.from_dict({"quality": "publication", "h_far": 4.0, "tau_ve": 2.0})
    assert s.h_bead == QUALITY_PRESETS["publication"]["h_bead"] and s.h_far == 4.0 and s.tau_ve == 2.0
    assert s.dt == "adaptive" and Scene.preset("draft").h_bead > Scene.preset("standard").h_bead
    with pytest.raises(ValueError, match="quality='best'"):
        Scene.from_dict({"quality": "best"})


@pytest.mark.parametrize("quality", ["draft", "standard", "publication"])
def test_presets_pick_the_five_field_mesh_only_where_auto_resolves_to_it(quality):
    from ngcyto.scene import QUALITY_PRESETS, REDUCED_QUALITY_PRESETS

    five, reduced = QUALITY_PRESETS[quality], REDUCED_QUALITY_PRESETS[quality]
    s = Scene.preset(quality)
    assert s.formulation == "auto" and s.resolved_formulation == "five-field" and s.h_bead == five["h_bead"]
    # scenes the five-field system does not cover get the reduced form and its (finer) preset mesh
    assert Scene.preset(quality, tau_vis=1e-4).h_bead == five["h_bead"]  # Brinkman: w is a sixth unknown
    for fields_ in (dict(tau_pe=math.inf), dict(tau_vis=1e-4, discretization="p1-stabilized"),
                    dict(discretization="p1-stabilized"),
                    dict(alpha=1.0), dict(formulation="reduced")):
        s = Scene.preset(quality, **fields_)
        assert s.resolved_formulation == "reduced", fields_
        assert (s.h_bead, s.h_far, s.dt_tolerance) == (reduced["h_bead"], reduced["h_far"], reduced["dt_tolerance"])
    # the TOML path expands the same way, "inf" included; an explicit mesh field still wins
    s = Scene.from_dict({"quality": quality, "tau_pe": "inf", "h_far": 4.0})
    assert s.resolved_formulation == "reduced" and s.h_bead == reduced["h_bead"] and s.h_far == 4.0
    assert Scene.preset(quality, formulation="seven-field").h_bead == five["h_bead"]


def test_a_preset_says_which_table_it_took_and_what_it_capped():
    """Issue 40 item 5: a preset that switches table because of the scene says so (ngcyto run prints the note)."""
    assert Scene.preset("standard").preset_note == "standard: the five-field preset: h_bead 0.05, h_far 10.0"
    note = Scene.preset("standard", tau_pe=math.inf).preset_note
    assert "the reduced form's preset" in note and "impermeable" in note and "h_bead 0.015" in note
    note = Scene.preset("standard", geometry="axisymmetric", domain_size=20.0).preset_note
    assert "axisymmetric preset" in note and "h_far 5.0" in note and "capped at domain_size/4" in note
    assert "P1" in Scene.preset("draft", discretization="p1-stabilized").preset_note or \
        "Taylor-Hood" in Scene.preset("draft", discretization="p1-stabilized").preset_note
    assert "h_bead" not in Scene.preset("draft", h_bead=0.3).preset_note  # an explicit field is not the preset's
    assert Scene().preset_note is None and Scene.preset("standard").replace(tau_ve=2.0).preset_note is None
    assert Scene.from_dict({"quality": "draft", "tau_pe": "inf"}).preset_note.startswith("draft: the reduced")


def test_auto_formulation_follows_the_scene():
    s = Scene(formulation="auto")
    assert s.resolved_formulation == "five-field"
    assert s.replace(tau_pe=math.inf).resolved_formulation == "reduced"  # no pore flow: nothing to project
    assert s.replace(tau_vis=1e-5).resolved_formulation == "five-field"  # Brinkman's w is a sixth unknown
    assert s.replace(tau_vis=1e-5, discretization="p1-stabilized").resolved_formulation == "reduced"
    assert s.replace(alpha=1.0).resolved_formulation == "reduced"  # singular at rest without pre-stretch
    assert s.replace(alpha=1.001).resolved_formulation == "five-field"
    assert Scene().resolved_formulation == "five-field"  # the default since 0.3 (the "standard" preset's)
    assert Scene(**LEGACY_DEFAULTS).resolved_formulation == "reduced"


def test_quadrature_degree_range_depends_on_the_discretization():
    """Degree 2 cannot carry a P2 history projection (Taylor–Hood) but can a P1 one."""
    with pytest.raises(ValueError, match="history"):
        Scene(quadrature_degree=2)
    assert Scene(quadrature_degree=2, discretization="p1-stabilized").quadrature_degree == 2
    assert Scene(quadrature_degree=8.0).quadrature_degree == 8


# ---------------------------------------------------------------------------- groups and field metadata
def test_groups_and_flat_fields_are_one_scene(tmp_path):
    from ngcyto.settings import Flow, Material, Solver

    grouped = Scene(material=Material(tau_ve=2.0, alpha=1.05), flow=Flow(tau_pe=0.5), solver=Solver(compile="none"))
    flat = Scene(tau_ve=2.0, alpha=1.05, tau_pe=0.5, compile="none")
    assert grouped == flat and hash(grouped) == hash(flat)
    assert flat.material.tau_ve == flat.tau_ve == 2.0 and flat.solver.compile == "none"
    # a flat field next to its group overrides it
    assert Scene(material=Material(tau_ve=2.0), tau_ve=3.0).tau_ve == 3.0
    # TOML: one table per group, round trip; the flat [scene] table of earlier versions still loads
    text = flat.to_toml(tmp_path / "s.toml")
    assert "[material]" in text and "[solver]" in text and "[scene]" not in text
    assert Scene.from_toml(tmp_path / "s.toml") == flat
    (tmp_path / "old.toml").write_text("[scene]\ntau_ve = 2.0\nalpha = 1.05\ntau_pe = 0.5\ncompile = \"none\"\n")
    assert Scene.from_toml(tmp_path / "old.toml") == flat
    assert repr(flat) == "Scene(tau_ve=2.0, alpha=1.05, tau_pe=0.5, compile='none')"


def test_group_tables_are_checked(tmp_path):
    with pytest.raises(ValueError, match=r"\[material\] 'tau_pe': not a field of this group; it belongs in \[flow\]"):
        Scene.from_dict({"material": {"tau_pe": 1.0}})
    with pytest.raises(ValueError, match="did you mean 'tau_ve'"):
        Scene.from_dict({"material": {"tau_vee": 1.0}})
    with pytest.raises(ValueError, match=r"material=.*expected an ngcyto.settings.Material"):
        Scene(material={"tau_ve": 1.0})
    (tmp_path / "broken.toml").write_text("[material\ntau_ve = 1\n")
    with pytest.raises(ValueError, match="broken.toml: not valid TOML"):
        Scene.from_toml(tmp_path / "broken.toml")
    with pytest.raises(AttributeError, match="did you mean 'tau_pe'"):
        Scene().tau_p


def test_removed_options_load_only_with_their_remaining_value():
    """Old scene files and sweep records carry pore_shell / isochoric_split / newton_predictor at the value that
    remains; any other value is refused, saying why."""
    assert Scene(pore_shell="auto", isochoric_split="j-2/d", newton_predictor="tangent") == Scene()
    for name, value in (("pore_shell", "pointwise"), ("isochoric_split", "j-2"), ("newton_predictor", "none")):
        with pytest.raises(ValueError, match=f"{name}: removed in ngcyto 0.2"):
            Scene.from_dict({name: value})


def test_field_metadata_drives_runtime_identity_and_axes():
    from ngcyto.scene import structure_key
    from ngcyto.settings import field_names, meta
    from ngcyto.surrogate import AXIS_FIELDS, LOG_AXES

    assert set(AXIS_FIELDS) == {"tau_ve", "tau_pe", "tau_vis", "alpha", "theta_ve", "power_law_exponent", "frequency"}
    assert set(LOG_AXES) == {"tau_ve", "tau_pe", "tau_vis"}
    assert meta("tau_pe").unit == "a/V" and meta("domain_size").unit == "a"
    # runtime fields do not change the structure; structural ones do
    assert structure_key(Scene(tau_pe=0.1, hold_time=3.0, newton_rtol=1e-6)) == structure_key(Scene())
    assert structure_key(Scene(alpha=1.05)) != structure_key(Scene())
    assert structure_key(Scene(compile="none")) != structure_key(Scene())
    # execution settings change cost, not the numbers: not part of a result's identity
    assert set(field_names(execution=True)) == {"compile", "linear_solver", "pressure_level", "jacobian_reuse"}
    assert Scene(compile="none", linear_solver="umfpack").identity() == Scene().identity()
    assert Scene(tau_ve=2.0).identity() != Scene().identity()
    # the physical scales only report results in SI: neither identity nor structure
    assert set(field_names(reporting=True)) == {"bead_diameter", "bead_speed", "stiffness", "geometry_factor"}
    scaled = Scene(bead_diameter=1e-6, bead_speed=1e-6, stiffness=100.0)
    assert scaled.identity() == Scene().identity() and structure_key(scaled) == structure_key(Scene())
    assert "tau_ve = 1.0 [a/V]" in Scene.describe()


def test_paper_setting_is_one_preset():
    paper = Scene.preset("paper")
    assert (paper.formulation, paper.discretization, paper.stabilization_modulus, paper.dt) == \
        ("seven-field", "p1-stabilized", "eq38", "paper")
    # where the seven-field system does not apply the reduced form is built on the same elements
    imp = Scene.preset("paper", tau_pe=math.inf)
    assert (imp.formulation, imp.discretization) == ("reduced", "p1-stabilized")
    assert Scene.from_dict({"quality": "paper", "tau_ve": 2.0}).tau_ve == 2.0


# ---------------------------------------------------------------------------- no silent acceptance (issue 35 item 5)
@pytest.mark.parametrize("fields, message", [
    (dict(hold_dt_growth=1.3), r"hold_dt_growth=1\.3: grades a fixed step .* adaptive"),
    (dict(alpha_s=0.1), r"alpha_s=0\.1: .* Taylor–Hood is stable without it"),
    (dict(stabilization_modulus="eq38", network="axes"), r"stabilization_modulus='eq38': is the modulus of Eq\. 37"),
    (dict(geometry="axisymmetric", symmetric=False), r"symmetric=False: .* meridian half-plane"),
    (dict(network_quadrature=15), r"network_quadrature=15: .* coordinate-axis network"),
])
def test_an_option_other_choices_make_meaningless_is_refused(fields, message):
    with pytest.raises(ValueError, match=message):
        Scene(**fields)


def test_the_same_options_are_accepted_where_they_mean_something():
    assert Scene(hold_dt_growth=1.3, dt=0.01).hold_dt_growth == 1.3
    assert Scene(alpha_s=0.1, discretization="p1-stabilized").alpha_s == 0.1
    assert Scene(symmetric=False).symmetric is False
    assert Scene(network="isotropic", network_quadrature=15).network_quadrature == 15
    # at their defaults they are carried by every scene, meaningful or not
    assert Scene(geometry="axisymmetric").symmetric is True and Scene().alpha_s == 0.2


def test_far_size_follows_a_small_container():
    """h_far follows domain_size when only the latter is given (it failed on h_far, a field the user never set);
    presets too; an explicit h_far is checked as given."""
    assert Scene(domain_size=10.0).h_far == 2.5
    assert Scene(domain_size=100.0).h_far == 10.0
    assert Scene.preset("standard", domain_size=20.0).h_far == 5.0
    assert Scene.preset("standard", tau_pe=math.inf, domain_size=100.0).h_far == 5.0  # the reduced preset's own
    with pytest.raises(ValueError, match=r"h_far=5\.0: allowed range \(0, domain_size/4 = 2\.5\]"):
        Scene(domain_size=10.0, h_far=5.0)


def _as_code(value):
    """A field default as TOML reads it back (tuples as lists, named tuples as tables)."""
    import tomllib

    from ngcyto.jsonio import toml_value

    return tomllib.loads(f"x = {toml_value(value)}")["x"]


def test_the_user_guide_field_table_is_every_field_with_its_code_default():
    """docs/user-guide.md "Scene fields" includes the table generated from the field metadata (issue 35 item 6: the
    hand-written table had drifted on layer_refinement, dt and viscoelastic_weight and lacked 14 fields); every row
    of it reads back as the field's default."""
    import re
    import tomllib
    from pathlib import Path

    from ngcyto.settings import FIELDS

    guide = (Path(__file__).parent.parent / "docs" / "user-guide.md").read_text()
    assert "{include} generated/scene-fields.md" in guide[guide.index("## Scene fields"):]
    rows = docs_tables().scene_fields_table().splitlines()[2:]
    assert [re.match(r"\| \w+ \| `(\w+)` \|", r).group(1) for r in rows] == list(FIELDS)
    for row, (name, (group, field)) in zip(rows, FIELDS.items()):
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", row)[1:-1]]
        assert cells[0] == group, row
        if field.default is None or field.default == ():
            assert cells[2] == "omitted", row
        else:
            assert tomllib.loads(f"x = {cells[2].strip('`')}")["x"] == _as_code(field.default), row


#: names the docs set in `name = value` form that are not scene fields: physical inputs (``[physical]``), the
#: preset key, the options removed in 0.2, a fit result's attribute and a sweep constant
DOCS_NON_FIELDS = {"quality", "model_adequate", "REAL_COMPILE_MIN_POINTS"}


def test_every_option_value_the_docs_name_is_one_the_code_accepts():
    """Each `name = value` in docs/*.md and README.md names a scene field (or a known other key) and a value its
    field accepts; a sweep's `compile` may also be "auto"."""
    import re
    import tomllib
    from pathlib import Path

    from ngcyto.physical import PHYSICAL_INPUTS
    from ngcyto.scene import REMOVED_FIELDS
    from ngcyto.settings import BATCH_COMPILE_MODES, FIELDS, meta, plain

    root = Path(__file__).parent.parent
    known = DOCS_NON_FIELDS | set(PHYSICAL_INPUTS) | set(REMOVED_FIELDS)
    checked, wrong = 0, []
    for path in [*sorted((root / "docs").glob("*.md")), root / "README.md"]:
        for m in re.finditer(r"`(\w+) = ([^`]+)`", path.read_text()):
            name, text = m.groups()
            if name not in FIELDS:
                if name not in known:
                    wrong.append((path.name, name, "not a scene field"))
                continue
            try:
                value = plain(tomllib.loads(f"x = {text}")["x"])
            except tomllib.TOMLDecodeError:
                continue  # a symbol, not a value (`alpha = α`)
            if name == "compile" and value in BATCH_COMPILE_MODES:
                checked += 1
                continue
            try:
                meta(name).check(name, value) if meta(name).check else None
                checked += 1
            except ValueError as err:
                wrong.append((path.name, name, str(err)))
    assert not wrong, wrong
    assert checked >= 60


def test_maxwell_branches_and_power_law_fields():
    """Issue 36: the branches round-trip through TOML (an array of tables or inline tables), are one component,
    and every way of giving the spectrum twice or half is a named error."""
    branches = [{"theta": 0.5, "tau": 1e-3}, {"theta": 0.3, "tau": 1.0}]
    s = Scene(maxwell_branches=branches)
    assert Scene.from_toml_text(s.to_toml()) == s
    tables = Scene.from_toml_text("[material]\n[[material.maxwell_branches]]\ntheta = 0.5\ntau = 1e-3\n"
                                  "[[material.maxwell_branches]]\ntheta = 0.3\ntau = 1.0\n")
    assert tables == s and tables.viscoelasticity.total_theta == pytest.approx(0.8)
    assert [b.tau for b in s.viscoelasticity.branches] == [1e-3, 1.0] and s.has_history
    assert not Scene(maxwell_branches=[{"theta": 0.5, "tau": "inf"}]).has_history
    one = Scene(maxwell_branches=[{"theta": 0.835, "tau": 1.0}])
    assert one.viscoelasticity.branches == Scene().viscoelasticity.branches
    for bad, match in ((dict(maxwell_branches=branches, tau_ve=2.0), "tau_ve=2.0: is the single Maxwell branch"),
                       (dict(maxwell_branches=branches, theta_ve=0.5), "theta_ve=0.5: is the single"),
                       (dict(maxwell_branches=branches, relaxation="power-law", power_law_exponent=0.3),
                        "relaxation='power-law': shapes the single branch"),
                       (dict(maxwell_branches=[{"theta": 0.5}]), "branch 1 has keys"),
                       (dict(maxwell_branches=[{"theta": 0.5, "tau": 0.0}]), r"branch 1 tau=0.0: allowed range"),
                       (dict(maxwell_branches=[{"theta": 0.5, "tau": 1.0}] * 65), "at most 64"),
                       (dict(relaxation="power-law"), "needs power_law_exponent"),
                       (dict(relaxation="power-law", power_law_exponent=1.0), r"allowed range \(0, 1\)"),
                       (dict(relaxation="power-law", power_law_exponent=0.3, tau_ve=math.inf), "finite tau_ve"),
                       (dict(power_law_exponent=0.3), "power_law_exponent=0.3: is the exponent"),
                       (dict(maxwell_branches=branches, experiment="confined-compression"), "Terzaghi")):
        with pytest.raises(ValueError, match=match):
            Scene(**bad)
    p = Scene(relaxation="power-law", power_law_exponent=0.3, tau_ve=1e-2)
    series = p.viscoelasticity.prony
    assert series.max_relative_error <= 0.01 and series.t_end == p.total_time
    assert p.viscoelasticity.total_theta == pytest.approx(p.theta_ve, rel=0.01)
    assert Scene.from_toml_text(p.to_toml()) == p
