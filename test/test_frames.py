import math

import numpy as np
import pytest

from shroudfan_sim.model import frames as fr


@pytest.mark.parametrize(
    "e", [(0.3, -0.4, 1.2), (-2.0, 1.2, -3.0), (0.0, 0.0, 0.0), (0.1, 1.5, 0.2)]
)
def test_euler_quat_roundtrip(e):
    q = fr.quat_from_euler(*e)
    assert np.linalg.norm(q) == pytest.approx(1.0)
    assert np.allclose(fr.euler_from_quat(*q), e, atol=1e-12)
    C = fr.quat_to_dcm(q)
    assert np.allclose(C @ C.T, np.eye(3), atol=1e-14)
    assert np.allclose(fr.dcm_to_quat(C), np.array(q) * np.sign(q[0]), atol=1e-12)


def test_dcm_matches_paper_position_equations():
    ph, th, ps = 0.2, -0.3, 0.7
    C = fr.euler_to_dcm(ph, th, ps)
    s, c = math.sin, math.cos
    paper = np.array(
        [
            [
                c(th) * c(ps),
                s(ph) * s(th) * c(ps) - c(ph) * s(ps),
                c(ph) * s(th) * c(ps) + s(ph) * s(ps),
            ],
            [
                c(th) * s(ps),
                s(ph) * s(th) * s(ps) + c(ph) * c(ps),
                c(ph) * s(th) * s(ps) - s(ph) * c(ps),
            ],
            [-s(th), s(ph) * c(th), c(ph) * c(th)],
        ]
    )
    assert np.allclose(C, paper, atol=1e-14)


def test_ground_normal_is_paper_lambda():
    ph, th = 0.25, -0.4
    lam = fr.ground_normal_body(ph, th, 1.0)
    assert np.allclose(
        lam, [-math.sin(th), math.sin(ph) * math.cos(th), math.cos(ph) * math.cos(th)], atol=1e-14
    )
    assert np.allclose(fr.inclined_ground_normal(0.3), [0, math.sin(0.3), math.cos(0.3)])


def _enu_axes(euler):
    q = fr.quat_ned_frd_to_enu_flu(fr.quat_from_euler(*euler))
    return fr.quat_to_dcm(q)  # columns: FLU body axes in ENU


def test_rep103_pitch_up():
    C = _enu_axes((0.0, 0.3, 0.0))
    assert C[2, 0] == pytest.approx(math.sin(0.3))  # nose (body x) points up in ENU
    assert C[1, 0] == pytest.approx(math.cos(0.3))  # and north at zero heading


def test_rep103_right_roll():
    C = _enu_axes((0.3, 0.0, 0.0))
    assert C[2, 1] == pytest.approx(math.sin(0.3))  # right roll: the left wing (FLU y) rises


def test_rep103_yaw_to_east():
    C = _enu_axes((0.0, 0.0, math.pi / 2))
    assert np.allclose(C[:, 0], [1, 0, 0], atol=1e-12)  # heading east: body x along ENU x
    assert np.allclose(C[:, 2], [0, 0, 1], atol=1e-12)  # body up along ENU up


def test_vector_maps_both_ways():
    v = np.array([1.0, 2.0, 3.0])
    assert np.allclose(fr.ned_to_enu(v), [2, 1, -3])
    assert np.allclose(fr.enu_to_ned(fr.ned_to_enu(v)), v)
    assert np.allclose(fr.frd_to_flu(v), [1, -2, -3])
    assert np.allclose(fr.flu_to_frd(fr.frd_to_flu(v)), v)
    q = fr.quat_from_euler(0.3, -0.5, 2.0)
    back = fr.quat_enu_flu_to_ned_frd(fr.quat_ned_frd_to_enu_flu(q))
    assert np.allclose(back, np.array(q) * np.sign(q[0]), atol=1e-12)
    # a body vector maps the same through either convention
    vb = np.array([0.4, -1.0, 2.0])
    vn = fr.quat_to_dcm(q) @ vb
    ve = fr.quat_to_dcm(fr.quat_ned_frd_to_enu_flu(q)) @ fr.frd_to_flu(vb)
    assert np.allclose(ve, fr.ned_to_enu(vn), atol=1e-12)


def test_heading_conventions_enu_yaw_and_ned_psi():
    """REP 103 yaw (from east towards north) and the paper's NED heading (from north towards
    east) describe the same direction: east is yaw 0 = psi pi/2, north is yaw pi/2 = psi 0."""
    assert fr.ned_heading_from_enu_yaw(0.0) == pytest.approx(math.pi / 2)
    assert fr.ned_heading_from_enu_yaw(math.pi / 2) == pytest.approx(0.0, abs=1e-15)
    assert fr.ned_heading_from_enu_yaw(math.pi) == pytest.approx(-math.pi / 2)
    for yaw in (-3.0, -1.0, 0.3, 2.9):
        psi = fr.ned_heading_from_enu_yaw(yaw)
        assert fr.enu_yaw_from_ned_heading(psi) == pytest.approx(yaw)
        # the body x axis of heading psi (NED) is the ENU direction of yaw
        fwd = fr.euler_to_dcm(0.0, 0.0, psi) @ [1.0, 0.0, 0.0]
        assert fr.ned_to_enu(fwd) == pytest.approx([math.cos(yaw), math.sin(yaw), 0.0], abs=1e-12)


def test_vectorised_quaternion_algebra_composes_as_the_rotation_matrices():
    """frames.quat_mul / quat_conj / quat_from_rotvec / quat_canonical (the sensors' and the
    deck frame's algebra, moved here from the sensor module): the product's matrix is the
    product of the matrices, the conjugate undoes a rotation, a rotation vector turns about
    its axis by its length, and the canonical form is the same rotation with w >= 0."""
    rng = np.random.default_rng(5)
    a = fr.quat_canonical(rng.normal(size=(20, 4)))
    b = fr.quat_canonical(rng.normal(size=(20, 4)))
    ab = fr.quat_mul(a, b)
    for i in range(20):
        assert np.allclose(
            fr.quat_to_dcm(ab[i]), fr.quat_to_dcm(a[i]) @ fr.quat_to_dcm(b[i]), atol=1e-12
        )
    assert np.allclose(fr.quat_mul(fr.quat_conj(a), a), [1.0, 0.0, 0.0, 0.0], atol=1e-12)
    v = np.array([0.0, 0.0, 0.3])  # 0.3 rad about z
    C = fr.quat_to_dcm(fr.quat_from_rotvec(v))
    assert np.allclose(C @ [1.0, 0.0, 0.0], [math.cos(0.3), math.sin(0.3), 0.0], atol=1e-12)
    assert np.array_equal(fr.quat_from_rotvec(np.zeros(3)), [1.0, 0.0, 0.0, 0.0])
    assert np.all(a[:, 0] >= 0.0)
    assert np.allclose(fr.quat_canonical(-a), a, atol=1e-15)


def test_a_relative_rotation_in_flu_axes_and_the_tilt_of_a_frame():
    """quat_frd_to_flu is the rotation matrix conjugated by the FRD <-> FLU axis map, both
    ways; tilt_from_dcm is the angle between the frame's z axis and the vertical."""
    q = np.array(fr.quat_from_euler(0.3, -0.2, 1.1))
    F = fr.FRD_TO_FLU
    assert np.allclose(fr.quat_to_dcm(fr.quat_frd_to_flu(q)), F @ fr.quat_to_dcm(q) @ F)
    assert np.allclose(fr.quat_flu_to_frd(fr.quat_frd_to_flu(q)), q)
    C = fr.euler_to_dcm(0.3, -0.2, 1.1)
    assert fr.tilt_from_dcm(C) == pytest.approx(math.acos(math.cos(0.3) * math.cos(-0.2)))
    assert fr.tilt_from_dcm(fr.euler_to_dcm(0.0, 0.0, 2.0)) == pytest.approx(0.0)
    assert np.allclose(fr.tilt_from_dcm(np.stack([C, np.eye(3)])), [fr.tilt_from_dcm(C), 0])
