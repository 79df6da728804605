"""Conformance to the paper's stated results (shroudfan_sim/analysis/conformance/) as tests.

Every statement of the conformance report is one test.  Those that hold must keep holding
(a regression fails CI).  Those that depart are listed in DEPARTS with the reason and run as
``xfail(strict=True)``: they are evaluated every time, and a departure that starts to hold
XPASSes, which strict mode turns into a failure, so the list (and docs/conformance.md) must
be updated when the physics changes - nothing starts or stops holding unnoticed.  A new
check must be classified here (test_every_statement_classified).

The report takes a few seconds (trim sweeps and root loci at five heights), so the module is
marked slow (`make test`, not `make test-fast`); the smoothness, stall and hover-derivative
checks also have fast unit tests in test_rotors.py and test_hull.py.
"""

import os

import pytest

from shroudfan_sim.analysis import conformance as conf

pytestmark = pytest.mark.slow

DEPARTS = {
    "fig8_torque_minor": "with the duct lift's power paid (hull.duct_lift_power = 1, the default) "
    "the shrouded C_Q at equal collective is 14-21 % above the free rotor's",
    "fig10_cmt_slope": "the shrouded image saturates near g_max below h/R ~ 0.6: the shrouded "
    "C_mT slope stops growing there",
    "fig10d_r50_attitude": "at h/R >= 1.5 tilting the R-50 rotor leaves C_Q unchanged to 1e-5 "
    "(it falls only at h/R <= 1)",
    "fig11b_moment_10": "64 N m at 10 m/s against about 100: in this hull model the trim moment "
    "at 20 m/s is 2.6-3.9 times that at 10 m/s (Ref. 1: 1.8), no M1, M2 holds both",
    "fig11b_moment_rising": "the hull moment peaks at 25 m/s and falls (Ref. 1 rises to 30 m/s)",
    "fig11d_cyclic_min_20": "delta_B has no minimum near 20 m/s at h/R 2, 3",
    "fig11_h1_envelope_end": "the longitudinal cyclic saturates (18 m/s) before the rim touches",
    "fig12_inclined_infeasible": "the model trims over a 20 deg inclined ground at every speed",
    "fig13a_phugoid_real_axis": "the phugoid reaches the real axis at 15 m/s (paper: about 8)",
    "fig13a_lo_rs_constant": "L.O. and R.S. change by 65-85 % from 5 to 20 m/s",
    "fig13a_ps_minimum": "P.S. keeps falling to 35 m/s",
    "fig13_lo_stable_ground": "at h/R = 1 the lateral oscillation is unstable above 8 m/s",
    "fig13_phugoid_margin": "the phugoid is still unstable at h/R = 1, V = 5 m/s",
    "physics_smooth_pitch_moment": "the rotor pitch-moment slope is smooth but not monotone below "
    "h/R 0.65 (image saturation)",
    "physics_shrouded_ground_bounded": "the shrouded rotors' own T/T_inf reaches 1.74 at "
    "h/R = 0.5 (the image factor the paper's 10 % ground-effect power cut asks for)",
    "physics_no_stall_trims": "the h/R = 0.5 hover trim has sections past Cl_max (now modelled "
    "post-stall, not linear)",
    "physics_momentum_drag": "the momentum drag of the through-flow is off by default "
    "(hull.momentum_drag = 0: X_u -0.0095 against -0.24 1/s; on, even refitted as a whole, it "
    "holds one statement fewer)",
}


@pytest.fixture(scope="module")
def evaluated():
    return conf.run()


@pytest.fixture(scope="module")
def report(evaluated):
    return {e.id: e for e in evaluated[0]}


def test_every_statement_classified():
    ids = [proto.id for proto, _ in conf.CHECKS]
    assert len(ids) == len(set(ids)), "duplicate conformance ids"
    unknown = sorted(set(DEPARTS) - set(ids))
    assert not unknown, f"DEPARTS lists ids that are not checks: {unknown}"


def _params():
    out = []
    for proto, _ in conf.CHECKS:
        marks = []
        if proto.id in DEPARTS:
            marks = [pytest.mark.xfail(reason=DEPARTS[proto.id], strict=True)]
        out.append(pytest.param(proto.id, marks=marks, id=proto.id))
    return out


@pytest.mark.parametrize("sid", _params())
def test_statement(report, sid):
    e = report[sid]
    assert e.holds, f"{sid} departs: {e.reason} ({e.value})"


def test_report_renders(report, tmp_path):
    entries = list(report.values())
    md = conf.markdown(entries)
    assert md.count("### `") == len(entries)
    doc = conf.to_json(entries)
    assert doc["summary"]["statements"] == len(entries)
    # against an earlier report that lacks an entry (one added since): marked new
    old = dict(doc, entries=[d for d in doc["entries"] if d["id"] != entries[0].id])
    md = conf.markdown(entries, baseline=old)
    assert f"| `{entries[0].id}` | {entries[0].where} | **{entries[0].verdict}** | (new) |" in md
    assert doc["summary"]["hold"] == sum(e.holds for e in entries)


def test_a_check_without_a_trim_departs_naming_the_condition(params):
    # with the momentum drag on and no retune there is no level trim at h/R 0.5, 5-10 m/s
    # (the rim reaches the ground); the root-locus checks there used to fail to evaluate
    # ("not evaluated: TypeError"), now they depart naming the condition
    p = params.with_overrides({"hull.momentum_drag": 1.0})
    entries, _ = conf.run(p, only={"fig13d_all_stable_h05"})
    (e,) = entries
    assert not e.holds and e.reason.startswith("no level trim at h/R 0.5"), e.reason
    assert "TypeError" not in e.reason and None in e.value["max_real"]


def test_an_envelope_cut_short_is_not_read_as_a_shape(params):
    # hull.M2 = 0.27 (found by the whole-set fit: it held 3 more statements) makes the
    # longitudinal cyclic saturate above 21 m/s out of ground effect: the trims end there,
    # and the moment "rising to 30 m/s" and the P.S. "minimum near 20 m/s" held only because
    # the data ended.  Now the trims' range is part of those statements, and the paper's
    # 0-35 m/s level-flight range is a statement of its own.
    p = params.with_overrides({"hull.M2": 0.27})
    ids = {"fig13a_trims_to_35", "fig11b_moment_rising", "fig13a_ps_minimum"}
    entries, _ = conf.run(p, only=ids)
    got = {e.id: e for e in entries}
    assert set(got) == ids
    assert not any(e.holds for e in entries), {e.id: e.reason for e in entries}
    assert "no level trim beyond 21 m/s" in got["fig13a_trims_to_35"].reason
    assert "no level trim beyond 21 m/s" in got["fig11b_moment_rising"].reason
    assert got["fig13a_ps_minimum"].value["last_speed_mps"] <= 21.0


def test_plots_are_written(evaluated, tmp_path):
    names = [
        "conformance_thrust_vs_height.png",
        "conformance_thrust_ratio.png",
        "conformance_fig10_slopes.png",
        "conformance_r50_torque.png",
    ]
    files = conf.plots(evaluated[1], str(tmp_path))
    assert [os.path.basename(f) for f in files] == names
    for f in files:
        with open(f, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
