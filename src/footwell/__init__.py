"""footwell: forward-dynamics simulation of a braking driver's legs in a frontal crash.

After Hardin, Su & van den Bogert (2004), "Foot and ankle forces during an automobile
collision: the influence of muscles", J. Biomech. 37:1861-1870.
"""

__version__ = "0.1.0"
