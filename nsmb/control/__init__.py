"""Controllers behind one interface (see :mod:`nsmb.control.base`)."""

from nsmb.control.base import Controller, Sensors

__all__ = ["Controller", "Sensors"]
