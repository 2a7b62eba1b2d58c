"""The common bilateral template: transparency of the four-channel scheme, PERR as a special case,
P–F."""

import numpy as np
import pytest

from nsmb.teleop.cases import TABLE41_NOMINAL, TABLE41_REAL
from nsmb.teleop.fourchannel import kinesthetic, perr, responses, transparent
from nsmb.teleop.models import Plant1DOF, freqresp_tf, local_controller
from nsmb.teleop.transfer import LoopSpec, structure_response

W = np.logspace(-2, 2, 40)
M, S = Plant1DOF(0.8, 0.3), Plant1DOF(1.2, 0.5)


def _Ze(k, d):
    return lambda s: d * s + k


@pytest.mark.parametrize("k, d", [(1.0, 0.0), (100.0, 5.0), (1e4, 50.0)])
def test_four_channel_is_transparent_without_delay(k, d):
    """Lawrence: with C1 = Z_s + C_s, C4 = Z_m + C_m, C2 = 1 + C6, C3 = 1 + C5, Z_t = Z_e and
    Q_s = Q_m for every environment (delay-free)."""
    Cm = lambda s: 50.0 + 10.0 * s  # noqa: E731
    Cs = lambda s: 80.0 + 12.0 * s  # noqa: E731
    arch = transparent(M, S, Cm, Cs, C5=0.5, C6=0.2)
    s = 1j * W
    r = responses(s, arch, M, S, _Ze(k, d))
    assert np.max(np.abs(r["Qs/Fh"] / r["Qm/Fh"] - 1)) < 1e-10
    assert np.max(np.abs(r["Z_t"] - (d * s + k)) / np.maximum(1.0, np.abs(d * s + k))) < 1e-9


def test_transparent_loop_is_singular_in_free_motion():
    """With Z_e = 0 the two position channels cancel: (Z_m + C_m)(Z_s + C_s) − C_1 C_4 = 0, the
    delay-free transparent scheme is ill-posed in free motion (needs the force channels)."""
    Cm = lambda s: 50.0 + 10.0 * s  # noqa: E731
    Cs = lambda s: 80.0 + 12.0 * s  # noqa: E731
    arch = transparent(M, S, Cm, Cs)
    s = 1j * W
    det = (1 / M.freqresp(s) + Cm(s)) * (1 / S.freqresp(s) + Cs(s)) - arch.C1(s) * arch.C4(s)
    scale = np.abs(arch.C1(s) * arch.C4(s))
    assert np.max(np.abs(det) / scale) < 1e-12


def test_delay_destroys_transparency():
    Cm = lambda s: 50.0 + 10.0 * s  # noqa: E731
    Cs = lambda s: 80.0 + 12.0 * s  # noqa: E731
    arch = transparent(M, S, Cm, Cs)
    s = 1j * W
    r = responses(s, arch, M, S, _Ze(100.0, 5.0), T1=0.1, T2=0.1)
    assert np.max(np.abs(r["Z_t"] / (5.0 * s + 100.0) - 1)) > 0.1


def test_template_reproduces_perr_4_1_4_2():
    """PERR coefficients with F_h ≡ K_m (Q_ref − Q_m) and Z_e = 0: Q_s/Q_ref equals the plain
    PERR loop of the §5.2 structure."""
    eps, Td = 0.25, 0.7
    arch = perr(TABLE41_NOMINAL, TABLE41_NOMINAL, eps)
    s = 1j * W
    r = responses(s, arch, TABLE41_REAL, TABLE41_REAL, _Ze(0.0, 0.0), T1=Td, T2=Td)
    Km = freqresp_tf(*local_controller(1.1, 0.11, 0.0, eps), s)
    # operator F_h = K_m (Q_ref − Q_m): Q_m = G_mh (F_h) → Q_m = G_mh K_m Q_ref/(1 + G_mh K_m)
    qm_ref = r["Qm/Fh"] * Km / (1 + r["Qm/Fh"] * Km)
    qs_ref = r["Qs/Fh"] * Km / (1 + r["Qm/Fh"] * Km)
    spec = LoopSpec(TABLE41_REAL, TABLE41_REAL, TABLE41_NOMINAL, TABLE41_NOMINAL, eps, Td, Td, Td,
                    mode="plain")
    ref = structure_response(s, spec)
    assert np.max(np.abs(qs_ref - ref["Qs/Qref"]) / np.abs(ref["Qs/Qref"])) < 1e-9
    assert np.max(np.abs(qm_ref - ref["Qm/Qref"]) / np.abs(ref["Qm/Qref"])) < 1e-9


def test_kinesthetic_force_feedback_reflects_the_environment():
    """P–F: at low frequency the operator feels k_f times the environment stiffness on top of the
    master device; k_f = 0 reflects nothing."""
    s = 1j * np.array([1e-3])
    k_env = 200.0
    z = {}
    for kf in (0.0, 0.5, 1.0):
        arch = kinesthetic(S, 0.1, kf)
        z[kf] = responses(s, arch, M, S, _Ze(k_env, 0.0))["Z_t"][0].real
    # slave follows the master statically (K_s has DC gain B̃/2ε, environment pushes back)
    Ks0 = 0.5 / (2 * 0.1)
    qs_over_qm = Ks0 / (Ks0 + k_env)
    assert z[0.0] == pytest.approx(M.C, abs=1e-3)
    assert z[1.0] == pytest.approx(k_env * qs_over_qm, rel=1e-3)
    assert z[0.5] == pytest.approx(0.5 * z[1.0], rel=1e-3)
    with pytest.raises(ValueError, match="k_f"):
        kinesthetic(S, 0.1, -1.0)
