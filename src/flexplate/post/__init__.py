"""Output of the user's results: VTU/XDMF files (:mod:`.vtk`) and PNG views (:mod:`.view`).

The paper's Figures 4 and 5 and its convergence plot are the paper's: :mod:`flexplate.paper.figures`.
"""
