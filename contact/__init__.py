"""contact — the per-step contact problem of nsmb as plain data, and its solvers.

Never imports ``nsmb`` (like Siconos's numerics library). The compiled kernels for the
engine's hot loop are in :mod:`contact.kernels`.
"""
