"""Bilateral teleoperation with IMPACT time-delay compensation (Denasi 2015, ch. 4).

Modules, one job each:

* :mod:`nsmb.teleop.models` — 1-DOF plants (4.3)–(4.10), local controllers by model
  inversion (4.13)–(4.19), Tustin / exact ZOH discretisation, Coulomb compensation (4.52)–(4.53).
* :mod:`nsmb.teleop.filters` — discrete filters as second-order sections built from zeros,
  poles and gain.
* :mod:`nsmb.teleop.design` — the disturbance-estimator design (4.25)–(4.38).
* :mod:`nsmb.teleop.transfer` — closed-loop transfer functions (4.21)–(4.24), (4.44) and the
  frequency-domain solution of the IMPACT signal flow reconstructed from the thesis's
  equations (Fig. 4.7 is not in the text).
* :mod:`nsmb.teleop.robustness` — β(ω) (4.45), |l_a(jω)|, margins, Nyquist (Sec. 4.3.3).
* :mod:`nsmb.teleop.channel` — the delayed packet channel (constant / time-varying / dropouts).
* :mod:`nsmb.teleop.simulate` — the compiled per-sample loop (IMPACT, Smith, PERR).
* :mod:`nsmb.teleop.controllers` — IMPACT's master and slave behind the controller contract
  (:mod:`nsmb.control.base`), the linear devices and their per-sample loop.
* :mod:`nsmb.teleop.scattering` — wave-variable (scattering) baseline (Niemeyer–Slotine form;
  the thesis does not give the structure of its ref. [97]).
* :mod:`nsmb.teleop.reference` — the App. G constant-jerk point-to-point profile.
* :mod:`nsmb.teleop.plots` — thesis-style figures (Agg backend).
"""
