"""Scene ``ft-impedance-setpoint``: thesis §2.7 study 1 / App. B.1 (see :mod:`.ft_impedance`)."""

from nsmb.scenes.ft_impedance_engine import scene

SCENE = scene("setpoint")
