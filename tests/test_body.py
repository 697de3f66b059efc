"""Personal bodies (deliversim.model.body): scaling, the generated twin, bad bodies, trends."""

from __future__ import annotations

import tomllib
from importlib import resources

import mujoco
import numpy as np
import pytest

from deliversim.cli_errors import UsageError
from deliversim.dynamics import point_kinematics
from deliversim.dynamics.functions import dynamics_functions
from deliversim.model import anthropometry as anthro
from deliversim.model.body import BodySpec, body_toml, scaled_data, skeleton_for
from deliversim.model.mjcf import load_model
from deliversim.model.skeleton import load_skeleton, skeleton_from_data
from deliversim.tasks.carry import CarrySettings
from mj_reference import _loads, _mismatch, _mj_twin

WOMAN_P5 = BodySpec(**anthro.population("female", 5))  # 1.525 m, 51.3 kg
MAN_P95 = BodySpec(**anthro.population("male", 95))  # 1.870 m, 110.7 kg
REFERENCE = BodySpec(anthro.REFERENCE_STATURE, anthro.REFERENCE_MASS, "male")


@pytest.fixture(scope="module")
def data_file():
    return tomllib.loads(resources.files("deliversim.model").joinpath("data/skeleton.toml").read_text())


def test_the_thesis_body_is_the_data_file_exactly(skeleton, data_file):
    assert skeleton_for(None) is skeleton and skeleton_for(BodySpec()) is skeleton
    assert skeleton_for(REFERENCE) is skeleton  # every factor 1: the packaged object itself
    scaled = scaled_data(REFERENCE)
    for name, link in data_file["links"].items():
        for k in ("length", "mass", "izz", "com"):
            assert scaled["links"][name][k] == link[k], (name, k)
    for name, joint in data_file["joints"].items():
        assert scaled["joints"][name]["torque"] == joint["torque"] and scaled["joints"][name]["angle"] == joint["angle"]
    for table in ("supplement", "contact"):
        assert scaled[table] == data_file[table]
    twin = skeleton_from_data(scaled, "scaled")
    for attr in ("q_lower", "q_upper", "tau_lower", "tau_upper"):
        np.testing.assert_array_equal(getattr(twin, attr), getattr(skeleton, attr))
    for i, b in skeleton.bodies.items():
        assert (twin.bodies[i].mass, twin.bodies[i].com, twin.bodies[i].izz) == (b.mass, b.com, b.izz)
    assert skeleton.stature == anthro.REFERENCE_STATURE and skeleton.sex == "male"


@pytest.mark.parametrize("body", [WOMAN_P5, MAN_P95, BodySpec(1.70, 70.0, "female")], ids=str)
def test_scaling_rules(skeleton, body):
    s = skeleton_for(body)
    r = body.resolved()
    sL, sM = r.stature / anthro.REFERENCE_STATURE, r.body_mass / anthro.REFERENCE_MASS
    assert s.total_mass == pytest.approx(r.body_mass, rel=1e-12)  # the torso closure makes it exact
    for link, length in skeleton.lengths.items():
        assert s.lengths[link] == pytest.approx(length * sL, rel=1e-12)
    assert s.standing_height == pytest.approx(skeleton.standing_height * sL, rel=1e-12)
    np.testing.assert_array_equal(s.q_lower, skeleton.q_lower)  # ranges of motion unchanged
    np.testing.assert_array_equal(s.q_upper, skeleton.q_upper)
    ratio = anthro.STRENGTH_RATIO[r.sex]
    for j, region in ((4, "upper"), (5, "upper"), (3, "trunk"), (6, "lower"), (7, "lower"), (8, "lower")):
        k = sM * sL * ratio[region]
        assert s.tau_upper[j] == pytest.approx(skeleton.tau_upper[j] * k, rel=1e-12)
        assert s.tau_lower[j] == pytest.approx(skeleton.tau_lower[j] * k, rel=1e-12)
    np.testing.assert_array_equal(s.tau_upper[:3], skeleton.tau_upper[:3])  # root bounds are not strength
    thigh = s.bodies[6]
    seg = anthro.DE_LEVA["thigh"][r.sex]
    assert thigh.mass == pytest.approx(skeleton.bodies[6].mass * sM * seg[0] / anthro.DE_LEVA["thigh"]["male"][0])
    assert -thigh.com[0] / s.lengths["thigh"] == pytest.approx(1.0 - seg[1])  # de Leva's centre, DH frame at the knee


def test_women_are_weaker_than_men_of_the_same_size_in_the_arms_most():
    """Laubach's (1976) absolute ratios come back for the survey's mean woman and man."""
    mean = anthro.SURVEY_MEANS
    woman = skeleton_for(BodySpec(mean["female"]["stature"], mean["female"]["mass"], "female"))
    man = skeleton_for(BodySpec(mean["male"]["stature"], mean["male"]["mass"], "male"))
    for j, region in ((5, "upper"), (3, "trunk"), (7, "lower")):
        assert woman.tau_upper[j] / man.tau_upper[j] == pytest.approx(anthro.LAUBACH_RATIO[region], rel=1e-9)
    assert anthro.STRENGTH_RATIO["female"]["upper"] < anthro.STRENGTH_RATIO["female"]["trunk"] < 1.0


@pytest.mark.parametrize("body", [WOMAN_P5, MAN_P95], ids=str)
def test_data_file_round_trip(body):
    """body/skeleton.toml (body_toml) reads back to the same skeleton."""
    a = skeleton_for(body)
    b = skeleton_from_data(tomllib.loads(body_toml(body)), "file")
    for i in a.bodies:  # floats are written as their shortest repr: exact
        assert (a.bodies[i].mass, a.bodies[i].com, a.bodies[i].izz) == (b.bodies[i].mass, b.bodies[i].com,
                                                                        b.bodies[i].izz)
    np.testing.assert_array_equal(a.tau_upper, b.tau_upper)
    assert (b.stature, b.sex) == (a.stature, a.sex)


@pytest.mark.parametrize("body", [WOMAN_P5, MAN_P95], ids=str)
def test_generated_twin_matches_the_scaled_body(body, sample_states):
    """Masses, forward kinematics and inverse dynamics (with a box and foot loads) of the
    generated MJCF against the scaled data, as for the default body."""
    skel = skeleton_for(body)
    m = load_model(skel)
    assert m.body_subtreemass[m.body("pelvis").id] - m.body_mass[m.body("box").id] == pytest.approx(
        skel.total_mass, rel=1e-9)
    rng = np.random.default_rng(7)
    q, qd, qdd = sample_states(rng, 30)
    fns = dynamics_functions(skel)
    d = mujoco.MjData(m)
    pts = point_kinematics(skel, q)[0]
    for k in range(len(q)):
        d.qpos[:] = q[k]
        mujoco.mj_kinematics(m, d)
        for name in ("hand", "heel_r", "toe_l", "shoulder"):
            np.testing.assert_allclose(d.site_xpos[m.site(name).id][1:], pts[k][fns.point_index(name)], atol=1e-9)
    data = _mj_twin(m, 8.0)
    f, mo = _loads(rng, len(q))
    assert _mismatch(skel, m, data, q, qd, qdd, 8.0, f, mo).max() < 1e-8


@pytest.mark.parametrize(("body", "says"), [
    (BodySpec(1.30, 45.0, "female"), "stature = 1.3 m is out of range; allowed: [1.45, 1.95] m"),
    (BodySpec(2.10, 100.0, "male"), "stature = 2.1 m is out of range"),
    (BodySpec(1.80, 150.0, "male"), "body mass = 150 kg is out of range; allowed: [40, 130] kg"),
    (BodySpec(1.50, 100.0, "female"), "BMI of 44.4"),
    (BodySpec(1.90, 55.0, "male"), "BMI of 15.2"),
    (BodySpec(sex="other"), "sex = 'other' is not allowed; allowed: female, male"),
])
def test_bad_bodies_refused(body, says):
    with pytest.raises(UsageError) as e:
        body.validate()
    assert says in str(e.value) and "\n" not in str(e.value)


def test_the_survey_bodies_are_accepted():
    for sex in anthro.SEXES:
        for p in (5, 50, 95):
            BodySpec(**anthro.population(sex, p)).validate()


def test_a_missing_measure_is_the_sexs_median():
    r = BodySpec(sex="female").resolved()
    assert (r.stature, r.body_mass) == (anthro.SURVEY["female"]["stature"][50], anthro.SURVEY["female"]["mass"][50])
    assert BodySpec(stature=1.8).resolved().sex == "male"


def test_a_taller_body_takes_a_longer_default_step():
    short, tall = skeleton_for(WOMAN_P5), skeleton_for(MAN_P95)
    steps = [CarrySettings.for_model("thesis", leg_length=s.standing_height).length
             for s in (short, load_skeleton(), tall)]
    assert steps[0] < steps[1] < steps[2]
    assert steps[1] == CarrySettings.for_model("thesis").length  # the thesis's legs: the default as before


def test_seeds_are_made_geometrically_similar_for_another_body():
    """tasks.seeds.similar_start: lengths (pelvis point, balls, box offsets) times the
    stature ratio, angles and forces as stored; the thesis's body untouched."""
    from deliversim.tasks.carry import carry_numerics, carry_problem
    from deliversim.tasks.seeds import LENGTH_COORDS, library, similar_start

    seed = library("carry")[0]
    base = carry_problem(load_skeleton(), carry_numerics())
    assert similar_start(base, seed.x) is seed.x
    pb = carry_problem(skeleton_for(WOMAN_P5), carry_numerics())
    k = 1.525 / anthro.REFERENCE_STATURE
    assert pb.length_scale == pytest.approx(k) and pb.structure_key == base.structure_key
    a, b = pb.layout.unpack(seed.x), pb.layout.unpack(similar_start(pb, seed.x))
    for j, name in enumerate(pb.coords.names):
        factor = k if name in LENGTH_COORDS else 1.0
        np.testing.assert_allclose(b["C"][:, j], factor * a["C"][:, j], rtol=1e-15)
        np.testing.assert_allclose(b["U"][:, j + 2 * pb.layout.n_ind], factor * a["U"][:, j + 2 * pb.layout.n_ind])
    np.testing.assert_array_equal(b["F"], a["F"])
    np.testing.assert_allclose(b["extra"], np.asarray(a["extra"]) * [k, k, 1.0])
