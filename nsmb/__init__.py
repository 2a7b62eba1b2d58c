"""nsmb — nonsmooth multibody simulation for contact and grasp research.

The engine (Moreau time-stepping of the measure differential inclusion, thesis
(3.39)–(3.41)), robot models, the controllers of Denasi (2015) and replay live
here; the per-step contact problems and their solvers live in the separate
``contact`` package, which never imports ``nsmb``.
"""

from pathlib import Path as _Path

import contact as _contact
from contact.jit_cache import invalidate_stale as _invalidate_stale

__version__ = "0.1.0"

# numba's cache does not see edits of callees in other files (nsmb's kernels call contact's):
# drop nsmb's cached machine code whenever nsmb's or contact's sources changed.
_invalidate_stale(_Path(__file__).parent, [_Path(_contact.__file__).parent])
