"""Parameter sets of the thesis's teleoperation cases (Sec. 4.4, 4.5), shared by problems and
tests."""

from __future__ import annotations

from nsmb.teleop.models import Plant1DOF

#: Sec. 4.4, Table 4.1: "real" devices and nominal models (B unit printed kg m², read as N m s/rad).
TABLE41_REAL = Plant1DOF(1.0, 0.1)
TABLE41_NOMINAL = Plant1DOF(1.1, 0.11)
TABLE41_TS = 1e-3
TABLE41_TD = 1.0
TABLE41_L = 1.25

#: Sec. 4.5.1, identified models (4.54) master and (4.55) slave (units m, N).
MASTER_IDENTIFIED = Plant1DOF(15.601, 15.673)
SLAVE_IDENTIFIED = Plant1DOF(9.871, 2.295)
#: Table 4.2: controller models perturbed by 50 % (inertia −50 %, damping +50 %).
MASTER_NOMINAL_50 = Plant1DOF(7.801, 23.51)
SLAVE_NOMINAL_50 = Plant1DOF(4.935, 3.443)

#: Coulomb compensation of the experiments (4.52)–(4.53): α = 50, τ̂_c,m = 1, τ̂_c,s = 0.6.
ALPHA = 50.0
TAU_C_HAT_MASTER = 1.0
TAU_C_HAT_SLAVE = 0.6
