"""Thesis ch. 4: delayed bilateral teleoperation under IMPACT (``teleop-delay``,
``teleop-robots``, ``teleop-contact``) on the :mod:`nsmb.teleop` library."""
