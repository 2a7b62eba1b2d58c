"""Measurement-only step solvers for ``disk-pile`` (not part of the nsmb package).

- :mod:`benchmarks.solvers.admm` — ADMM with a body-space factorisation;
- :mod:`benchmarks.solvers.tnnmg` — truncated nonsmooth Newton (TNNMG-type).

Both solve one saved step (:meth:`nsmb.studies.disk_pile.scene.DiskPile.step_data`) to the
scene's own natural-map residual; ``benchmarks/disk_pile_admm.py`` and
``benchmarks/disk_pile_tnnmg.py`` compare them with the scene's NSGS, ``docs/sweeps.md``
explains why neither is the default.
"""
