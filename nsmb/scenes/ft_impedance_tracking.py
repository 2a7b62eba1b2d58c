"""Scene ``ft-impedance-tracking``: thesis §2.7 study 2, Table 2.1 (see :mod:`.ft_impedance`)."""

from nsmb.scenes.ft_impedance_engine import scene

SCENE = scene("tracking")
