"""Fixed against non-fixed grasp on one planar task (``compare-grasps``): scene and figures."""
