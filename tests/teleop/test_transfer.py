"""Checks 2 and 3: the closed-loop polynomial (4.23) and the structure identity of the
reconstructed signal flow."""

import numpy as np
import pytest
from scipy import signal

from nsmb.teleop.cases import TABLE41_NOMINAL, TABLE41_REAL
from nsmb.teleop.design import a0_polynomial, sinusoid_phi
from nsmb.teleop.robustness import beta
from nsmb.teleop.transfer import (
    Gamma,
    LoopSpec,
    N_closed,
    controller_map_closed,
    gamma_coefficients,
    qm_over_qref_closed,
    qs_over_d_closed,
    structure_response,
)

# a range where neither closed form nor the linear solve loses digits to cancellation
W = np.logspace(-2, 2, 40)


@pytest.mark.parametrize("eps", [0.0165, 0.25, 1.0])
def test_gamma_coefficients_and_poles(eps):
    """Check 2: Γ = [ε⁴, 4ε³, 7ε², 6ε, 1]; roots εs ∈ {−0.21385, −1.78615, −1 ± 1.27202j}."""
    coef = gamma_coefficients(eps)
    assert np.allclose(coef, [eps**4, 4 * eps**3, 7 * eps**2, 6 * eps, 1.0], rtol=1e-15)
    s = 1j * W
    assert np.allclose(np.polyval(coef, s), Gamma(s, eps), rtol=1e-13)
    roots = np.sort_complex(np.roots(coef) * eps)
    expected = np.sort_complex(np.array([-1.78615, -1 - 1.27202j, -1 + 1.27202j, -0.21385]))
    assert np.max(np.abs(roots - expected)) < 1e-5
    # Routh: every first-column entry positive for ε > 0 → N stable; slowest τ = 4.676 ε,
    # taken from the poles of the code's Γ (not from the constants above)
    assert np.all(roots.real < 0)
    poles = np.roots(coef)
    tau_slow = 1.0 / np.min(np.abs(poles.real))
    assert tau_slow == pytest.approx(4.676 * eps, rel=1e-4)
    # and the step response of N = 1/Γ settles with that time constant: |1 - y| ∝ e^{-t/τ}
    t = np.array([20.0, 30.0]) * eps
    _, y = signal.step(signal.lti([1.0], coef), T=np.linspace(0.0, t[-1], 3001))
    tail = np.abs(1.0 - y[[2000, 3000]])
    assert np.log(tail[0] / tail[1]) / (t[1] - t[0]) == pytest.approx(1 / tau_slow, rel=1e-3)


CASES = {
    "fig4.8": dict(eps=0.25, L=1.25, A0=(8.5, 1.0), n=3, T0=2.0),
    "fig4.9": dict(eps=0.25, L=1.25,
                   A0=tuple(a0_polynomial("diophantine", n=5, T0=3.0, L=1.25,
                                          phi=sinusoid_phi([0.1, 0.25]))), n=5, T0=3.0),
    "fig4.13": dict(eps=0.045, L=0.3125, A0=(1.0,), n=3, T0=2.0),
}


@pytest.mark.parametrize("name", list(CASES))
def test_structure_identity(name):
    """Check 3: the §5.2 signal flow solved at s = jω (exact delays) equals (4.21), (4.22),
    (4.44), (4.45) to 1e-9 (nominal plants, T1 = T2 = L)."""
    c = CASES[name]
    P = TABLE41_NOMINAL
    spec = LoopSpec(P, P, P, P, c["eps"], c["L"], c["L"], c["L"], c["A0"], c["n"], c["T0"])
    s = 1j * W
    r = structure_response(s, spec)
    A0 = np.asarray(c["A0"])
    N = N_closed(s, c["eps"]) * np.exp(-c["L"] * s)  # Q_s/Q_ref = N e^{−Ls}
    rel = lambda a, b: np.max(np.abs(a - b) / np.abs(b))  # noqa: E731
    assert rel(r["Qs/Qref"], N) < 1e-9
    assert rel(r["Qs/D"], qs_over_d_closed(s, c["eps"], c["L"], A0, c["n"], c["T0"])) < 1e-9
    assert rel(r["Qm/Qref"], qm_over_qref_closed(s, c["eps"])) < 1e-9
    gff, gfb = controller_map_closed(s, c["eps"], c["L"], A0, c["n"], c["T0"])
    assert rel(r["G_ff"], gff) < 1e-9
    assert rel(r["G_fb"], gfb) < 1e-9
    # β (4.45) = |T̃ E / N| |G_ff / G_fb| from the structure's own controller map
    b_struct = np.abs(Gamma(s, c["eps"]) / (c["eps"] * s + 1) ** 2) * np.abs(r["G_ff"] / r["G_fb"])
    assert rel(b_struct, beta(W, c["eps"], c["L"], c["n"], c["T0"], A0)) < 1e-9


def test_limits_4_26():
    """(4.26): lim (1 + N e^{−2Ls}) = 2 and lim ε(εs+2)/(εs+1)² = 2ε as s → 0."""
    eps, L = 0.25, 1.25
    s = 1j * 1e-9
    assert (1 + N_closed(s, eps) * np.exp(-2 * L * s)).real == pytest.approx(2.0, rel=1e-8)
    assert (eps * (eps * s + 2) / (eps * s + 1) ** 2).real == pytest.approx(2 * eps, rel=1e-8)


def test_smith_variant_driven_by_v_is_not_4_22():
    """The reconstructed structure is specific — the plain PERR loop (no predictor) is not N."""
    P = TABLE41_NOMINAL
    spec = LoopSpec(P, P, P, P, 0.25, 1.0, 1.0, 1.0, (1.0,), 3, 2.0, mode="plain")
    s = 1j * W
    r = structure_response(s, spec)
    N = N_closed(s, 0.25) * np.exp(-1.0 * s)
    assert np.max(np.abs(r["Qs/Qref"] - N)) > 1e-2


def test_real_plant_changes_the_loop():
    """With G ≠ G̃ the structure no longer reproduces N (the identity is not vacuous)."""
    P, R = TABLE41_NOMINAL, TABLE41_REAL
    spec = LoopSpec(R, R, P, P, 0.25, 1.0, 1.0, 1.25, (8.5, 1.0), 3, 2.0)
    s = 1j * W
    r = structure_response(s, spec)
    assert np.max(np.abs(r["Qs/Qref"] - N_closed(s, 0.25) * np.exp(-s))) > 1e-3


def test_bad_loop_spec():
    P = TABLE41_NOMINAL
    with pytest.raises(ValueError, match="T1"):
        LoopSpec(P, P, P, P, 0.25, -1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="mode"):
        LoopSpec(P, P, P, P, 0.25, 1.0, 1.0, 1.0, mode="wave")
    with pytest.raises(ValueError, match="n must"):
        LoopSpec(P, P, P, P, 0.25, 1.0, 1.0, 1.0, n=0)
