"""Scene ``ft-impedance-tracking``: thesis §2.7 study 2, Table 2.1 (see :mod:`.study`)."""

from nsmb.studies.ft_impedance.scene import scene

SCENE = scene("tracking")
