"""poregrain — fluid-filled granular layers under shear.

A discrete-element model of 2D soft grains (Hertz–Mindlin contacts, rough shear walls)
coupled both ways to a continuum model of excess pore-fluid pressure (Goren, Aharonov,
Sparks & Toussaint 2011, Pure Appl. Geophys.). SI units throughout.
"""

__version__ = "0.1.0"
