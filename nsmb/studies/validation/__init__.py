"""Validation problems with analytic answers: bouncing ball, block and disk on an incline,
Newton's cradle."""
