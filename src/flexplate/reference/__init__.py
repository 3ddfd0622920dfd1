"""Reference solutions: Rayleigh-Ritz "Analytic" columns and closed forms."""

from .closed_form import cantilever_exact, iguchi_family, ssss_omega
from .ritz import RitzResult, parse_bc, ritz_inplane, ritz_transverse
from .ritz_studies import convergence, paper_degree, square_diagonal_classes

__all__ = [
    "RitzResult",
    "ritz_transverse",
    "ritz_inplane",
    "paper_degree",
    "convergence",
    "parse_bc",
    "square_diagonal_classes",
    "ssss_omega",
    "cantilever_exact",
    "iguchi_family",
]
