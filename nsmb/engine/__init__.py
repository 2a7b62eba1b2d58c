"""The time-stepping engine: one Moreau step and one compiled loop for every family of systems.

For a step ``[t_A, t_E]`` of length ``h`` (thesis (3.39)–(3.41), App. D), Moreau's midpoint
scheme:

1. ``t_M = t_A + h/2``, ``q_M = q_A ⊕ (h/2) u_A``; the controller's ``τ`` is evaluated once at
   ``(t_M, q_M, u_A)`` and held (a Python controller through ``numba.objmode``, or a compiled
   law in the loop);
2. ``M = M(q_M)``, ``h_M = h(q_M, u_A, t_M) + τ``, ``u_free = u_A + h M⁻¹ h_M`` (Cholesky of
   the block-diagonal or chain mass matrix); the planar ``h`` includes the force elements
   (:class:`nsmb.model.Spring`, :class:`nsmb.model.JointSpring`);
3. rows at ``q_M``: the bilateral rows (pins, welds), for the contacts with
   ``g_N(q_M) <= gap_tol`` (gap prediction) a normal row and ``nt`` tangent rows, and
   one row ``W_F = e_i`` per joint with set-valued Coulomb friction (thesis §2.8,
   :attr:`nsmb.model.ChainBody.joint_coulomb`, :attr:`nsmb.spatial.SpatialModel.joint_coulomb`);
4. ``M (u_E − u_A) − h h_M = W Λ`` eliminated for the impulses: the per-step problem
   ``ξ = G Λ + c``, ``G = Wᵀ M⁻¹ W`` (a :class:`contact.ContactProblem`, unknowns
   ``[bilateral, normals, tangents, joint friction]``; the joint friction rows are its box
   rows, ``-Λ_F ∈ h τ_c Sign(ξ_F)`` with ``c_F = u_free,i``), with Newton's impact law (D.26)
   ``c_N = W_Nᵀ u_free + e_N W_Nᵀ u_A``, the Kelvin–Voigt compliant row (3.119) at the step's
   end (``G_NN += 1/(h s)``, ``s = d + θ h k``) and the bilateral drift correction
   ``c_B = W_Bᵀ u_free + (2β/h) g_B(q_M)`` (:func:`nsmb.engine.rows.right_hand_side`); a
   planar contact on a moving half-plane (``HalfPlane(velocity=v)``) uses the relative
   velocity ``Wᵀu − (n·v, t·v)`` in ``c`` and the boundary at ``t_M``;
5. solved by the family's compiled solver (prox, with Lemke or a direct equality solve as
   fallback), or any :func:`contact.solve` method through the Python hook; a step no solver
   converges on is kept and flagged (``status 1``);
6. ``u_E = u_free + M⁻¹ W Λ``, ``q_E = q_M ⊕ (h/2) u_E``; the impulses are the next step's
   warm start; optionally the position projection moves ``q_E`` onto the constraints.

The θ-method (planar family) uses the same rows and the iteration matrix
``M_hat = M − θhC − θ²h²K`` for state-dependent smooth forces, and
``q_E = q_A + h[(1 − θ) u_A + θ u_E]``.

The family seam
---------------
:func:`run_steps` compiles one loop per specialisation ``(SPATIAL, LU, PROJ, PY, LAW,
SPARSE)`` (:func:`nsmb.engine.loop.loop_key`; ``SPARSE``: a planar model's
:class:`nsmb.model.ContactGroup`, whose steps 3.–5. are the sparse path of
:mod:`nsmb.engine.sparse` in place of the dense rows); the shared blocks
(:mod:`nsmb.engine.rows`: active set, rows, right-hand side, impulses, warm starts, records,
finite check) are written once, and the family-specific parts are kernels of the family's
module, selected by the closure constant ``SPATIAL`` (numba prunes the other family's branch
before typing, so a planar run neither imports nor compiles spatial code). A family —
planar (:mod:`nsmb.stepping`) and spatial (:mod:`nsmb.spatial.step`) today, a URDF tree
next — provides:

* a flat model with the contact parameters ``ct_mu, ct_eN, ct_eT, ct_k, ct_d``;
* a ``Work`` NamedTuple with a class attribute ``SPATIAL`` and the shared arrays (``qM, M, L,
  hv, ufree, kv_f, gaps, WN, gB, WB, act, Wa, Y, Gbuf, c, lam, xi, mu_a, warmB, warmN,
  warmT`` of shape ``(n_contacts, nt)``, and ``blk``, ``mask``: the column blocks of ``M``
  and the row masks of :func:`nsmb.engine.rows.apply_impulses`);
* a ``Records`` NamedTuple with the shared per-step arrays;
* kernels for the midpoint map, ``M``/``h_M``/``u_free``, the bilateral and contact rows
  (``W_N`` and ``nt`` tangent rows per contact), ``M⁻¹ Wᵀ`` and ``G``, the compiled solve, the
  tangent records and, optionally, the position projection.
"""

from nsmb.engine import options as _options
from nsmb.engine.loop import compiled_loop, loop_key, run_steps
from nsmb.engine.options import *  # noqa: F403 (the codes and the settings types)

__all__ = [*_options.__all__, "compiled_loop", "loop_key", "run_steps"]
