"""Colours shared by the HTML replay and the matplotlib animation."""

COLOR_NORMAL = 0x1F5FBF  # contact normals
COLOR_FORCE = 0xC0188C  # mean contact force on body a
COLOR_STICK = 0x2CA02C  # closed contact, sticking
COLOR_SLIP = 0xFF8C00  # closed contact, slipping
COLOR_IMPACT = 0xD62728  # a contact closed in the frame's window
