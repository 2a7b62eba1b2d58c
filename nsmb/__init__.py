"""nsmb — nonsmooth multibody simulation for contact and grasp research.

The engine (Moreau time-stepping of the measure differential inclusion, thesis
(3.39)–(3.41)), robot models, the controllers of Denasi (2015) and replay live
here; the per-step contact problems and their solvers live in the separate
``contact`` package, which never imports ``nsmb``.
"""

__version__ = "0.1.0"
