"""The absolute nodal coordinate formulation plates (Sec. 3 of the paper): shared shape
functions and cell maps (``shape.py``), Green-strain kernels (``green.py``), the thin plate
``ancf-tp`` (``thin.py``; its compiled kernel in ``elements/compiled``), its conforming bicubic
counterpart ``ancf-tp48`` (``thin48.py``, the same kernels) and the fully
parametrized plates ``ancf-fp``, ``ancf-fp-nl`` (``full.py``)."""
