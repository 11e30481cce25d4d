"""Loading protocols (issue 19 item 3): one interface (position, velocity, loading end, duration, must-hit times);
a measured path as `loading = "trace"`."""
import numpy as np
import pytest

from ngcyto import Scene, simulate
from ngcyto.loading import RampHold, Trace, ramp_hold_trace

COARSE = dict(domain_size=10.0, h_bead=0.2, h_far=2.0, hold_time=0.3, output_times=(), newton_rtol=1e-12,
              newton_atol=1e-13)


def test_ramp_hold_and_its_trace_answer_the_same():
    ramp, trace = RampHold(0.1, 0.3), Trace(*zip(*ramp_hold_trace(0.1, 0.3)))
    for t in np.linspace(0, 0.4, 41):
        assert trace.position(t) == pytest.approx(ramp.position(t), abs=1e-15)
    assert (trace.loading_end, trace.duration) == (ramp.loading_end, ramp.duration) == (0.1, 0.4)
    assert trace.velocity(0.05) == pytest.approx(1.0) and trace.velocity(0.2) == 0.0


@pytest.mark.parametrize("dt", [0.02, "adaptive"])
def test_a_ramp_hold_trace_runs_exactly_the_ramp_hold(dt):
    ideal = simulate(Scene(dt=dt, **COARSE))
    traced = simulate(Scene(dt=dt, loading="trace", trace=ramp_hold_trace(0.1, 0.3), **COARSE))
    # the same steps and the same forces to the solver's tolerance (Newton at 1e-12): the interpolated position
    # differs from min(t, Δx) by round-off, which the adaptive controller may carry into the step sizes
    assert ideal.time.size == traced.time.size and np.allclose(ideal.time, traced.time, rtol=1e-9, atol=0)
    for k in ("force", "force_skeleton", "force_pore", "bead_displacement"):
        scale = np.abs(ideal.series[k]).max()
        assert np.abs(traced.series[k] - ideal.series[k]).max() <= 1e-9 * scale, k
    assert traced.apparent_modulus == pytest.approx(ideal.apparent_modulus, rel=1e-9)


def test_a_measured_path_drives_the_bead():
    """A stage that accelerates over the first third of the ramp and overshoots into the hold by 2 %: the bead
    follows the trace (observed displacement = the trace), and the force differs from the ideal ramp's."""
    t = np.linspace(0, 0.4, 81)
    x = np.where(t < 0.1, 0.1 * (t / 0.1) ** 1.5, 0.1 * (1 + 0.02 * np.exp(-(t - 0.1) / 0.02)) - 0.002)
    x[0] = 0.0
    pairs = tuple(zip(t.tolist(), np.maximum.accumulate(np.minimum(x, 0.1)).tolist()))
    scene = Scene(loading="trace", trace=pairs, dt="adaptive", **COARSE)
    r = simulate(scene)
    assert np.allclose(r.bead_displacement, np.interp(r.time, t, [p[1] for p in pairs]), atol=1e-14)
    assert r.time[-1] == pytest.approx(0.4) and scene.loading_time == pytest.approx(t[np.argmax([p[1] for p in pairs])])
    ideal = simulate(Scene(dt="adaptive", **COARSE))
    assert abs(r.force[-1] / ideal.force[-1] - 1) > 1e-3  # a different path, a different force


def test_trace_round_trips_and_is_part_of_the_identity(tmp_path):
    s = Scene(loading="trace", trace=((0, 0), (0.05, 0.04), (0.1, 0.1), (0.5, 0.1)))
    s.to_toml(tmp_path / "s.toml")
    again = Scene.from_toml(tmp_path / "s.toml")
    assert again == s and again.trace[1] == (0.05, 0.04)
    assert s.identity() != s.replace(trace=((0, 0), (0.05, 0.05), (0.1, 0.1), (0.5, 0.1))).identity()


@pytest.mark.parametrize("fields, match", [
    (dict(loading="trace"), "needs the bead's path in `trace`"),
    (dict(trace=((0, 0), (1, 0.1))), "given with loading='ramp-hold'"),
    (dict(loading="trace", trace=((0, 0),)), "at least 2"),
    (dict(loading="trace", trace=((0.1, 0), (1, 0.1))), r"must start at \[0, 0\]"),
    (dict(loading="trace", trace=((0, 0), (0.5, 0.1), (0.5, 0.2))), r"pair 3 \(counting from 1, t = 0.5\)"),
    (dict(loading="trace", trace=((0, 0), (1, 1.2))), "within 1 "),
    (dict(loading="trace", trace="0,0;1,1"), "pairs"),
])
def test_bad_traces_are_named(fields, match):
    with pytest.raises(ValueError, match=match):
        Scene(**fields)
