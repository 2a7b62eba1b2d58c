"""``nonfixed-grasp-impact``: scenario S2 of the non-fixed grasp (thesis App. F).

Fingers start 10 mm off the disk and close under (3.136) while the disk falls; Newton
impacts with e_N = 0.99, e_T = 0 (Figs. F.1–F.5). Model, parameters and outputs as
:mod:`nsmb.studies.nonfixed_grasp.scene`.
"""

from __future__ import annotations

from nsmb.studies.base import Scene
from nsmb.studies.nonfixed_grasp.scene import make_build, make_run, scene_defaults

SCENE = Scene(
    "nonfixed-grasp-impact",
    "thesis App. F (S2): the disk comes into contact, e_N=0.99, bounces, then as S1 (F.1-F.5)",
    scene_defaults("S2"), make_build("S2"), h=4e-5, t_final=1.0, run=make_run("S2"))
