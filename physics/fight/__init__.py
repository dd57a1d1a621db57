"""Fighting kites (kenka-dako): line materials, line-on-line contact and wear, the abrasion bench
and the computer opponent's controller. Pure numerics, like the rest of ``physics``."""
