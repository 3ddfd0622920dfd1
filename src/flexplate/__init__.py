"""flexplate: thin flexible plate elements for multibody dynamics.

Implements the three elements compared in Schwab, Gerstmayr & Meijaard,
DETC2007-34754: the SPACAR discrete Kirchhoff triangle with large
displacements and rotations, and the fully parametrized and thin-plate
ANCF rectangles.
"""

__version__ = "0.1.0"
