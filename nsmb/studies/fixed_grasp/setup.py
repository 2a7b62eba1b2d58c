"""This project's set-up for §3.4.1 (the thesis does not give it): arm placement, tilted antipodal
grasp, object pose."""

from __future__ import annotations

import numpy as np

BASES = (np.array([0.0, -0.40, 0.60]), np.array([0.0, 0.40, 0.60]))
CHI_O0 = np.array([0.35, 0.0, 0.55])
R_O0 = np.eye(3)
# tilted grasp (hands 20° off the grasp line; restores rank Γ = 3 of Lemma 3.5), elbow up
Q1_TILTED = np.array([0.532039, 0.720918, -0.019059, -1.395765, 0.965561, -2.398490])
Q2_TILTED = np.array([-0.532039, 0.720918, -0.019059, 1.395765, 0.965561, 2.398490])
# untilted variant (approach along ±y): rank Γ = 2 structurally (Lemma 3.5's assumption fails)
Q1_UNTILTED = np.array([0.519146, 0.63694, -0.020239, -1.13458, 1.279765, -2.589831])
Q2_UNTILTED = Q1_UNTILTED * np.array([-1, 1, 1, -1, 1, -1])


def initial_joints(grasp: str = "tilted") -> tuple[np.ndarray, np.ndarray]:
    """Initial joint vectors for ``grasp`` in {"tilted", "untilted"}."""
    if grasp == "tilted":
        return Q1_TILTED.copy(), Q2_TILTED.copy()
    if grasp == "untilted":
        return Q1_UNTILTED.copy(), Q2_UNTILTED.copy()
    raise ValueError(f"grasp must be 'tilted' or 'untilted', got {grasp!r}")
