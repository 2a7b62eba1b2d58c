"""Bad input raises ValueError naming the parameter, before any stepping (issue 3 item 8)."""

import numpy as np
import pytest

from nsmb.model import Contact, Disk, HalfPlane, Model, RigidBody, State
from nsmb.simulate import simulate


def ball_model(**kw):
    return Model(bodies=(RigidBody("ball", 1.0, 0.004, Disk(0.1)),),
                 obstacles=(HalfPlane("ground"),), contacts=(Contact("ball", "ground", **kw),))


S0 = State(0.0, [0, 0.5, 0], [0, 0, 0])


@pytest.mark.parametrize("kw,word", [({"h": 0.0}, "h"), ({"h": -1e-3}, "h"),
                                     ({"t_final": -1.0}, "t_final"),
                                     ({"solver": "nope"}, "solver"),
                                     ({"scheme": "rk4"}, "scheme"),
                                     ({"theta": 0.0}, "theta")])
def test_bad_simulate_arguments(kw, word):
    args = {"h": 1e-3, "t_final": 0.1}
    args.update(kw)
    with pytest.raises(ValueError, match=word):
        simulate(ball_model(), S0, **args)


@pytest.mark.parametrize("kw,word", [({"mu": -0.1}, "mu"), ({"e_N": 1.5}, "e_N"),
                                     ({"e_T": -0.1}, "e_T")])
def test_bad_contact_parameters(kw, word):
    with pytest.raises(ValueError, match=word):
        ball_model(**kw)


def test_nan_state_and_wrong_size():
    with pytest.raises(ValueError, match="State.q"):
        State(0.0, [0, np.nan, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="State.q"):
        simulate(ball_model(), State(0.0, [0, 1], [0, 0]), h=1e-3, t_final=0.1)


def test_non_spd_mass_matrix():
    with pytest.raises(ValueError, match="mass"):
        RigidBody("b", -1.0, 0.1, Disk(0.1))
    with pytest.raises(ValueError, match="inertia"):
        RigidBody("b", 1.0, 0.0, Disk(0.1))


def test_unknown_names():
    with pytest.raises(ValueError, match="floor"):
        Model(bodies=(RigidBody("ball", 1.0, 0.004, Disk(0.1)),),
              contacts=(Contact("ball", "floor"),))


def test_singular_chain_mass_matrix_is_rejected_before_stepping():
    from nsmb.model import ChainBody
    from nsmb.robots.planar import planar_rr

    chain = planar_rr(m1=0.0, m2=0.0, I1=0.0, I2=0.0)
    model = Model(bodies=(ChainBody("arm", chain),))
    with pytest.raises(ValueError, match="mass matrix"):
        simulate(model, State(0.0, [0.1, 0.2], [0, 0]), h=1e-3, t_final=0.1)
