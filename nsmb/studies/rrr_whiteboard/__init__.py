"""The RRR whiteboard experiment of thesis §2.8 (``nsmb run rrr-whiteboard``)."""
