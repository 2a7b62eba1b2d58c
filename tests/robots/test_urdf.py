"""The URDF loader on small files written here: folding of fixed joints and of off-path
subtrees (against hand-built placements and analytic pendulum values), prismatic and
continuous joints, kept data (limits, damping, friction, collision primitives), and the
ValueErrors for files without a serial path or with unsupported joints."""

import pickle
import textwrap

import numpy as np
import pytest

from nsmb.robots import SerialChain
from nsmb.robots import dynamics as D
from nsmb.robots.urdf import load_urdf


def _write(tmp_path, body, name="robot"):
    p = tmp_path / f"{name}.urdf"
    p.write_text(f'<?xml version="1.0"?>\n<robot name="{name}">\n'
                 + textwrap.dedent(body) + "</robot>\n")
    return p


def _link(name, mass=None, xyz="0 0 0", rpy="0 0 0", I=(0.02, 0.025, 0.03, 0.001, 0.0, 0.002),
          collision=""):
    inertial = "" if mass is None else f"""
      <inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/>
        <inertia ixx="{I[0]}" iyy="{I[1]}" izz="{I[2]}" ixy="{I[3]}" ixz="{I[4]}"
                 iyz="{I[5]}"/></inertial>"""
    return f'<link name="{name}">{inertial}{collision}</link>\n'


def _joint(name, jtype, parent, child, xyz="0 0 0", rpy="0 0 0", axis="0 0 1", extra=""):
    return (f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/>'
            f'<axis xyz="{axis}"/>{extra}</joint>\n')


LIMIT = '<limit lower="-1.5" upper="2.0" effort="30" velocity="4"/>'


def _rpy(r, p, y):
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler("xyz", [r, p, y]).as_matrix()


def _T(xyz, rpy=(0, 0, 0)):
    T = np.eye(4)
    T[:3, :3] = _rpy(*rpy)
    T[:3, 3] = xyz
    return T


def test_fixed_joints_fold_into_placements_and_tool(tmp_path):
    """base -fixed- mount -rev- l1 -fixed- l1b -prism- l2 -fixed- tip, against the same
    mechanism built from hand-composed placements."""
    body = (_link("base") + _link("mount", 2.0) + _link("l1", 1.2, "0.1 0 0.05", "0.3 0 0")
            + _link("l1b", 0.4, "0 0.2 0", "0 0.5 0.1") + _link("l2", 0.7, "0 0 0.1")
            + _link("tip")
            + _joint("f0", "fixed", "base", "mount", "0 0 0.3", "0 0 0.4")
            + _joint("j1", "revolute", "mount", "l1", "0.1 0 0", "0.2 0 0", "0 1 0",
                     LIMIT)
            + _joint("f1", "fixed", "l1", "l1b", "0.4 0 0", "0 0 1.0")
            + _joint("j2", "prismatic", "l1b", "l2", "0 0.1 0", "0 0.3 0", "1 0 0",
                     LIMIT)
            + _joint("f2", "fixed", "l2", "tip", "0 0 0.2", "0.1 0.2 0.3"))
    ch = load_urdf(_write(tmp_path, body))
    assert ch.joint_names == ("j1", "j2") and ch.link_names == ("base", "l1", "l2")
    assert ch.joint_types == ("revolute", "prismatic")
    X1 = _T([0, 0, 0.3], (0, 0, 0.4)) @ _T([0.1, 0, 0], (0.2, 0, 0))
    F1 = _T([0.4, 0, 0], (0, 0, 1.0))
    X2 = F1 @ _T([0, 0.1, 0], (0, 0.3, 0))
    # link 1 = l1 + l1b (parallel-axis), in l1's frame
    I = np.array([[0.02, 0.001, 0.0], [0.001, 0.025, 0.002], [0.0, 0.002, 0.03]])
    Ra, ca = _rpy(0.3, 0, 0), np.array([0.1, 0, 0.05])
    Rb = F1[:3, :3] @ _rpy(0, 0.5, 0.1)
    cb = F1[:3, :3] @ [0, 0.2, 0] + F1[:3, 3]
    c = (1.2 * ca + 0.4 * cb) / 1.6
    Ic = sum(m * ((ck - c) @ (ck - c) * np.eye(3) - np.outer(ck - c, ck - c)) + R @ I @ R.T
             for m, ck, R in ((1.2, ca, Ra), (0.4, cb, Rb)))
    ref = SerialChain.from_placements(
        [X1, X2], [[0, 1.0, 0], [1.0, 0, 0]], ("revolute", "prismatic"), masses=[1.6, 0.7],
        com=[c, [0, 0, 0.1]], inertia=[Ic, I], tool=_T([0, 0, 0.2], (0.1, 0.2, 0.3)))
    np.testing.assert_allclose(ch.masses, ref.masses, rtol=1e-15)
    np.testing.assert_allclose(ch.com, ref.com, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ch.inertia, ref.inertia, rtol=0, atol=1e-15)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, qd = rng.uniform(-1, 1, 2), rng.normal(0, 1, 2)
        np.testing.assert_allclose(D.ee_pose(ch, q), D.ee_pose(ref, q), rtol=0, atol=1e-15)
        M, b = D.mass_bias(ch, q, qd)
        M2, b2 = D.mass_bias(ref, q, qd)
        np.testing.assert_allclose(M, M2, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(b, b2, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(ch.position_limits, [[-1.5, 2.0], [-1.5, 2.0]])
    np.testing.assert_allclose(ch.torque_limits, [30, 30])
    np.testing.assert_allclose(ch.velocity_limits, [4, 4])


def test_pendulum_with_off_path_masses_is_analytic(tmp_path):
    """A hinge about y carrying point-like masses on fixed and on off-path movable joints
    (held at 0 clipped into the limits): M = Σ m r², g = -Σ m g x_c (θ = 0)."""
    tiny = (1e-9, 1e-9, 1e-9, 0, 0, 0)
    body = (_link("world") + _link("arm", 1.0, "0.5 0 0", I=tiny)
            + _link("bob", 2.0, I=tiny) + _link("slider", 0.5, I=tiny)
            + _link("finger", 0.25, I=tiny)
            + _joint("hinge", "continuous", "world", "arm", axis="0 1 0")
            + _joint("weld", "fixed", "arm", "bob", "1.0 0 0")
            # off-path slider: limits [0.1, 0.3] -> held at 0.1 along x
            + _joint("s", "prismatic", "arm", "slider", "0.2 0 0", axis="1 0 0",
                     extra='<limit lower="0.1" upper="0.3" effort="1" velocity="1"/>')
            # off-path hinge held at 0 -> finger at (0.2, 0, 0) + (0, 0, -0.4)
            + _joint("h2", "revolute", "arm", "finger", "0.2 0 -0.4", axis="0 0 1",
                     extra=LIMIT))
    ch = load_urdf(_write(tmp_path, body), tip_link="arm")
    assert ch.n == 1 and ch.joint_names == ("hinge",)
    np.testing.assert_array_equal(ch.position_limits, [[-np.inf, np.inf]])
    masses = {"arm": (1.0, [0.5, 0, 0]), "bob": (2.0, [1.0, 0, 0]),
              "slider": (0.5, [0.3, 0, 0]), "finger": (0.25, [0.2, 0, -0.4])}
    I_y = sum(m * (x**2 + z**2) for m, (x, _, z) in masses.values()) + 4 * 1e-9
    np.testing.assert_allclose(D.crba(ch, [0.0]), [[I_y]], rtol=1e-12)
    # rotation about +y by θ: z = -x sin θ + z_0 cos θ, so g = ∂V/∂θ = -Σ m g x at θ = 0
    g = 9.81
    np.testing.assert_allclose(D.gravity_torque(ch, [0.0]),
                               [-sum(m * g * x for m, (x, _, _) in masses.values())],
                               rtol=1e-12)
    assert ch.masses[0] == pytest.approx(3.75)


def test_data_kept_and_collision_primitives_placed(tmp_path):
    col = """
      <collision><origin xyz="0.1 0 0" rpy="0 0 0.5"/><geometry><box size="0.1 0.2 0.3"/>
      </geometry></collision>
      <collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.05" length="0.4"/>
      </geometry></collision>"""
    sph = ('<collision><geometry><sphere radius="0.07"/></geometry></collision>'
           '<collision><geometry><mesh filename="package://x/hand.stl" scale="2 2 2"/>'
           '</geometry></collision>')
    body = (_link("base", collision=col) + _link("l1", 1.0, collision=col)
            + _link("hand", 0.3, collision=sph)
            + _joint("j1", "revolute", "base", "l1", "0 0 0.1", axis="0 0 1",
                     extra=LIMIT + '<dynamics damping="0.7" friction="1.5"/>')
            + _joint("fx", "fixed", "l1", "hand", "0.5 0 0", "0 0 1.2"))
    ch = load_urdf(_write(tmp_path, body))
    np.testing.assert_allclose(ch.damping, [0.7])
    np.testing.assert_allclose(ch.static_friction, [1.5])
    assert ch.friction is None
    assert [len(c) for c in ch.collision] == [2, 4]
    box = ch.collision[1][0]
    assert box.kind == "box" and box.size == (0.1, 0.2, 0.3) and box.link == "l1"
    np.testing.assert_allclose(box.pose, _T([0.1, 0, 0], (0, 0, 0.5)), atol=1e-15)
    cyl = ch.collision[0][1]
    assert cyl.kind == "cylinder" and cyl.size == (0.05, 0.4)
    sphere, mesh = ch.collision[1][2], ch.collision[1][3]
    assert sphere.kind == "sphere" and sphere.size == (0.07,) and sphere.link == "hand"
    np.testing.assert_allclose(sphere.pose, _T([0.5, 0, 0], (0, 0, 1.2)), atol=1e-15)
    assert mesh.kind == "mesh" and mesh.filename == "package://x/hand.stl"
    assert mesh.size == (2.0, 2.0, 2.0)
    # the hand's frame (the default tip: the only leaf) is the tool
    np.testing.assert_allclose(ch.tool, _T([0.5, 0, 0], (0, 0, 1.2)), atol=1e-15)
    # a loaded chain pickles (sweep workers receive models this way) with its data
    back = pickle.loads(pickle.dumps(ch))
    assert back.collision[1][3].filename == mesh.filename and back.joint_names == ("j1",)
    np.testing.assert_array_equal(D.crba(back, [0.3]), D.crba(ch, [0.3]))


def _two_branches(extra_joint="", jtype="revolute"):
    return (_link("base", 1.0) + _link("a", 1.0) + _link("b", 1.0) + _link("c", 1.0)
            + _joint("ja", jtype, "base", "a", extra=LIMIT)
            + _joint("jb", "revolute", "a", "b", extra=LIMIT)
            + _joint("jc", "revolute", "a", "c", extra=LIMIT) + extra_joint)


@pytest.mark.parametrize("body, kw, word", [
    (_two_branches(), {}, "tip_link must be given: below 'base' the tree has leaves"),
    (_two_branches(), dict(tip_link="nope"), "tip_link 'nope' is not a link"),
    (_two_branches(), dict(base_link="b", tip_link="c"), "no serial path from base_link 'b'"),
    (_two_branches(jtype="floating"), dict(tip_link="b"), "joint 'ja' is floating"),
    (_two_branches(jtype="planar"), dict(tip_link="b"), "joint 'ja' is planar"),
    (_two_branches(jtype="fixed"), dict(tip_link="a"), "no movable joint"),
    (_two_branches('<link name="d"/>' + _joint("jd", "floating", "c", "d")),
     dict(tip_link="b"), "joint 'jd' is floating"),
    (_two_branches().replace('<joint name="jb" type="revolute"><parent link="a"/>',
                             '<joint name="jb" type="revolute"><parent link="a"/>'
                             '<mimic joint="ja"/>'), dict(tip_link="b"), "joint 'jb' mimics"),
])
def test_bad_files(tmp_path, body, kw, word):
    with pytest.raises(ValueError, match=word):
        load_urdf(_write(tmp_path, body), **kw)


def test_bad_paths_and_inertia(tmp_path):
    with pytest.raises(ValueError, match="path must be an existing URDF file"):
        load_urdf(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    for text in ("not xml at all", "<robot name='x'><link name='a'><inertial><mass "
                 "value='abc'/></inertial></link></robot>"):
        bad.write_text(text)
        with pytest.raises(ValueError, match="not a readable URDF file"):
            load_urdf(bad)
    bad.write_text("<robot name='x'></robot>")
    with pytest.raises(ValueError, match="has no links"):
        load_urdf(bad)
    body = (_link("base") + _link("l1", 1.0, I=(0.01, 0.01, 0.05, 0, 0, 0))
            + _joint("j1", "revolute", "base", "l1", extra=LIMIT))
    with pytest.raises(ValueError, match="chain 'base' -> 'l1'.*inertia\\[0\\].*triangle"):
        load_urdf(_write(tmp_path, body))
    ch = load_urdf(_write(tmp_path, body), inertia_check="psd")
    assert ch.n == 1
