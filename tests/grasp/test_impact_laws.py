"""A5/A6(a): a disk dropped on a fixed fingertip, frictionless, gravity off.

One impact step of the engine's Moreau scheme must give Newton's law γ⁺ = −e_N γ⁻ and the
kinetic-energy loss −(1 − e²)(γ⁻)²/(2 G_NN) exactly (G_NN = 1/m_o for a central impact).
"""

import math

import numpy as np
import pytest

from nsmb.model import Contact, Disk, FixedCircle, Model, RigidBody, State
from nsmb.simulate import simulate
from nsmb.studies.nonfixed_grasp.params import s1_params


@pytest.mark.parametrize("e", [0.0, 0.5, 0.99, 1.0])
def test_newton_law_and_energy_loss_of_one_impact(e):
    p = s1_params()
    a = math.radians(30.0)
    n = np.array([math.cos(a), math.sin(a)])                # finger → disk normal, as in S1
    tip = np.array([-0.103923, -0.51])
    centre = tip + (p.R + p.r_f) * n                         # touching
    model = Model(bodies=(RigidBody("disk", p.m_o, p.J_o, Disk(p.R)),),
                  obstacles=(FixedCircle("tip", tuple(tip), p.r_f),),
                  contacts=(Contact("disk", "tip", mu=0.0, e_N=e),), gravity=(0.0, 0.0))
    v = -0.4 * n + 0.1 * np.array([-n[1], n[0]])            # approaching, with a sliding part
    state = State(0.0, [centre[0], centre[1], 0.0], [v[0], v[1], 0.0])
    tr = simulate(model, state, h=p.h, t_final=p.h, tol=1e-12)
    g_minus = float(v @ n)
    assert tr.lambda_n[0, 0] > 0
    # the normal of the step is evaluated at q_M, a hair's rotation from n: use the engine's
    nM = tr.gamma_n_pre[0, 0] / g_minus
    assert nM == pytest.approx(1.0, abs=1e-5)
    assert tr.gamma_n[0, 0] == pytest.approx(-e * tr.gamma_n_pre[0, 0], abs=1e-9)
    T = [0.5 * p.m_o * float(tr.u[i, :2] @ tr.u[i, :2]) + 0.5 * p.J_o * tr.u[i, 2] ** 2
         for i in (0, 1)]
    dT = -(1 - e * e) * tr.gamma_n_pre[0, 0] ** 2 * p.m_o / 2       # G_NN = 1/m_o
    assert T[1] - T[0] == pytest.approx(dT, abs=1e-12)
    assert tr.lambda_t[0, 0] == 0.0                                 # frictionless
