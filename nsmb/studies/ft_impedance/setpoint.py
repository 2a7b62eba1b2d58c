"""Scene ``ft-impedance-setpoint``: thesis §2.7 study 1 / App. B.1 (see :mod:`.study`)."""

from nsmb.studies.ft_impedance.scene import scene

SCENE = scene("setpoint")
