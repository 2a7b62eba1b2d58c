"""A pile of disks in a box (``disk-pile``): an engine model with a contact group, run on the
engine's sparse path (:mod:`nsmb.engine.sparse`)."""
