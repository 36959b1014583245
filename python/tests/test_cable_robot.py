"""cspr.CableRobot: built-ins, importers, files, kinematics and errors."""

import pathlib
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cspr

DATA = pathlib.Path(__file__).resolve().parents[2] / "crates" / "cspr-core" / "data"
CASPR = DATA / "caspr"
WIREX = DATA / "wirex" / "IPAnema.wcrfx"

# WireX's published IPAnema 1 values (Scripts/wcUnitTest.py).
HOME_LENGTH = 2.6148040079516472
LENGTHS = [2.5882812830138846, 2.433762519228201, 2.659924810967408, 2.8019992862240346]
COLUMN = [
    -0.7881678136715315,
    0.4790823965454407,
    0.3863567714076135,
    0.023181406284456807,
    0.023181406284456807,
    0.018545125027565453,
]


def ipanemas():
    return {
        "builtin": cspr.CableRobot.builtin("ipanema1"),
        "caspr": cspr.CableRobot.from_caspr(
            CASPR / "IPAnema_1_bodies.xml", CASPR / "IPAnema_1_cables.xml"
        ),
        "wirex": cspr.CableRobot.from_wirex(WIREX),
    }


@pytest.mark.parametrize("source", ["builtin", "caspr", "wirex"])
def test_ipanema_matches_wirex_published_values(source):
    r = ipanemas()[source]
    assert (r.dof, r.cable_count, r.winch_count, r.kind) == (6, 8, 8, "spatial")
    np.testing.assert_allclose(r.cable_lengths([0, 0, 1, 1, 0, 0, 0]), HOME_LENGTH, rtol=0, atol=1e-15)
    pose = [0.1, 0.2, 1.0, 1.0, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(r.cable_lengths(pose), LENGTHS * 2, rtol=0, atol=1e-15)
    np.testing.assert_allclose(r.wrench_matrix(pose)[:, 0], COLUMN, rtol=0, atol=1e-15)


def test_builtins_and_their_shapes():
    sizes = {
        "paper": (6, 8, 4, "spatial", 7),
        "ipanema1": (6, 8, 8, "spatial", 7),
        "point4": (3, 4, 4, "point", 3),
        "example_point_xz": (2, 3, 3, "planar", 2),
        "example_point_xz_4_cables": (2, 4, 4, "planar", 2),
    }
    assert cspr.CableRobot.builtins() == list(sizes)
    for name, (n, m, k, kind, size) in sizes.items():
        r = cspr.CableRobot.builtin(name)
        assert (r.dof, r.cable_count, r.winch_count, r.kind) == (n, m, k, kind)
        assert r.home.shape == (size,)
        assert r.exits.shape == r.attachments.shape == (m, 3)
        assert r.f_min.shape == r.f_max.shape == r.winch.shape == (m,)
        poses = np.tile(r.home, (5, 1))
        assert r.cable_lengths(poses).shape == (5, m)
        assert r.wrench_matrix(poses).shape == (5, n, m)
        assert r.gravity_wrench(poses, payload=0.1).shape == (5, n)
        np.testing.assert_allclose(r.cable_lengths(r.home), r.home_lengths, rtol=0, atol=1e-15)
    assert cspr.CableRobot.paper() == cspr.CableRobot.builtin("paper")
    assert cspr.CableRobot.from_robot(cspr.Robot.paper()) == cspr.CableRobot.paper()
    np.testing.assert_array_equal(cspr.CableRobot.paper().winch, [0, 0, 1, 1, 2, 2, 3, 3])


def test_point4_published_forward_kinematics():
    r = cspr.CableRobot.builtin("point4")
    lengths = np.array([1362.0603, 1421.83276, 1223.78845, 1153.80164]) * 1e-3
    p = r.forward_kinematics(lengths, tol=1e-7)
    np.testing.assert_allclose(p * 1e3, [-100.000, 184.880, 471.622], rtol=0, atol=6e-4)
    with pytest.raises(cspr.ConvergenceError, match="residual"):
        r.forward_kinematics(lengths)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3),
    st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3),
)
def test_forward_kinematics_inverts_cable_lengths(p, a):
    r = cspr.CableRobot.builtin("ipanema1")
    angle = np.linalg.norm(a)
    axis = np.array(a) / angle if angle > 0 else np.zeros(3)
    q = np.concatenate([[p[0], p[1], 1.0 + p[2]], [np.cos(angle / 2)], np.sin(angle / 2) * axis])
    back = r.forward_kinematics(r.cable_lengths(q))
    if back[3] * q[3] < 0:
        back[3:] *= -1
    np.testing.assert_allclose(back, q, rtol=0, atol=1e-9)


def test_batched_forward_kinematics_and_guess():
    r = cspr.CableRobot.builtin("point4")
    poses = np.array([[0.0, 0.0, 0.5], [0.1, -0.1, 0.6], [-0.2, 0.15, 0.3]])
    back = r.forward_kinematics(r.cable_lengths(poses), guess=[0.0, 0.0, 0.4])
    np.testing.assert_allclose(back, poses, rtol=0, atol=1e-10)


def test_gravity_wrench_of_the_wirex_file_has_the_cog_lever():
    r = cspr.CableRobot.from_wirex(WIREX)
    w = r.gravity_wrench(r.home, payload=2.0)
    g = 9.81
    # 25 kg and the 2 kg payload at the centre of mass (0, 1, 0.2) m.
    np.testing.assert_allclose(w, [0, 0, -27 * g, -27 * g, 0, 0], rtol=0, atol=1e-12)
    batch = r.gravity_wrench(r.home, payload=[0.0, 2.0, 4.0])
    np.testing.assert_allclose(batch[:, 2], [-25 * g, -27 * g, -29 * g], rtol=0, atol=1e-12)
    np.testing.assert_allclose(batch[:, 3], [-25 * g, -27 * g, -29 * g], rtol=0, atol=1e-12)


def test_files_round_trip_and_pickle(tmp_path):
    for name in cspr.CableRobot.builtins():
        r = cspr.CableRobot.builtin(name)
        assert cspr.CableRobot.from_toml_str(r.to_toml()) == r
        assert cspr.CableRobot.from_json_str(r.to_json()) == r
        assert pickle.loads(pickle.dumps(r)) == r
        path = tmp_path / f"{name}.toml"
        path.write_text(r.to_toml())
        assert cspr.CableRobot.from_file(path) == r
        path = tmp_path / f"{name}.json"
        path.write_text(r.to_json())
        assert cspr.CableRobot.from_file(path) == r


def test_caspr_cable_sets():
    bodies, cables = CASPR / "Example_point_XZ_bodies.xml", CASPR / "Example_point_XZ_cables.xml"
    assert cspr.CableRobot.from_caspr(bodies, cables).cable_count == 3
    four = cspr.CableRobot.from_caspr(bodies, cables, cable_set="4_cables")
    np.testing.assert_array_equal(four.f_min, [5.0] * 4)
    with pytest.raises(cspr.InvalidInputError, match="3_cables"):
        cspr.CableRobot.from_caspr(bodies, cables, cable_set="7_cables")
    cogiro = cspr.CableRobot.from_caspr(CASPR / "CoGiRo_bodies.xml", CASPR / "CoGiRo_cables.xml")
    np.testing.assert_allclose(cogiro.com, [-0.034, -0.013, 0.264])


def test_bad_input_is_a_typed_error(tmp_path):
    r = cspr.CableRobot.builtin("ipanema1")
    with pytest.raises(cspr.InvalidInputError, match=r"shape \(7,\) or \(N, 7\)") as e:
        r.cable_lengths([0.0, 0.0, 1.0])
    assert e.value.field == "pose"
    with pytest.raises(cspr.InvalidInputError, match="unit quaternion"):
        r.wrench_matrix([0, 0, 1, 0, 0, 0, 0])
    with pytest.raises(cspr.InvalidInputError, match="finite"):
        r.wrench_matrix([0, 0, np.nan, 1, 0, 0, 0])
    with pytest.raises(cspr.InvalidInputError) as e:
        r.cable_lengths([[0, 0, 1, 1, 0, 0, 0], [0, 0, 1, 2, 0, 0, 0]])
    assert e.value.row == 1
    with pytest.raises(cspr.SingularError, match="cable 0"):
        r.wrench_matrix([-1.94, 1.44, 2.0, 1, 0, 0, 0])
    with pytest.raises(cspr.InvalidInputError, match="payload"):
        r.gravity_wrench(r.home, payload=-1.0)
    with pytest.raises(cspr.InvalidInputError, match="name"):
        cspr.CableRobot.builtin("nope")
    truncated = tmp_path / "cut.wcrfx"
    truncated.write_text(WIREX.read_text()[:1500])
    with pytest.raises(cspr.ParseError, match="malformed XML"):
        cspr.CableRobot.from_wirex(truncated)
    pulley = tmp_path / "pulley_cables.xml"
    text = (CASPR / "IPAnema_1_cables.xml").read_text()
    pulley.write_text(
        text.replace(
            "</attachments>",
            "<attachment><link>0</link><location>0 0 3</location></attachment></attachments>",
            1,
        )
    )
    with pytest.raises(cspr.ParseError, match="pulleys"):
        cspr.CableRobot.from_caspr(CASPR / "IPAnema_1_bodies.xml", pulley)
    with pytest.raises(cspr.MissingFileError):
        cspr.CableRobot.from_wirex(tmp_path / "missing.wcrfx")
    bad = r.to_toml().replace("f_min = 0.0", "f_min = 1000.0", 1)
    with pytest.raises(cspr.InvalidInputError, match=r"cables\[0\].f_min"):
        cspr.CableRobot.from_toml_str(bad)
