"""Runnable examples, each also a test with measured figures.

Every example is a function ``run(element=..., mesh=...) -> dict`` returning
``{"name", "element", "mesh", "checks": [{"what", "measured", "reference",
"tolerance", "passed"}, ...], "series": {...}}``; ``flexplate example NAME``
runs one from the command line, ``python -m flexplate.examples.statics``
runs the static ones.
"""

from __future__ import annotations

from dataclasses import dataclass


def check(what: str, measured: float, reference: float, tolerance: float, relative: bool = False,
          at_least: bool = False) -> dict:
    """One measured figure beside its reference value.

    ``at_least``: passes when ``measured >= reference - tolerance`` (e.g. an
    observed convergence order).
    """
    dev = abs(measured - reference) / (abs(reference) if relative and reference else 1.0)
    ok = measured >= reference - tolerance if at_least else dev <= tolerance
    return {
        "what": what,
        "measured": float(measured),
        "reference": float(reference),
        "tolerance": float(tolerance),
        "relative": relative,
        "passed": bool(ok),
    }


@dataclass(frozen=True)
class Example:
    name: str
    summary: str
    run: object
    elements: tuple
    default_mesh: int
    #: why the example has no model file (examples/), if it has none
    no_model_file: str = ""
    #: element options the example runs with where its element has them (``flexplate example
    #: --option`` overrides them); None: the example takes no element options
    options: dict | None = None

    def element_options(self, element: str, given=()) -> dict:
        """The options of a run of ``element``: the example's that the element has, updated by
        ``given`` (``(name, value)`` pairs; an element without them refuses them when it is built)."""
        from ..elements.base import element_class
        from ..errors import InputError

        given = dict(given)
        if self.options is None:
            if given:
                name, value = next(iter(given.items()))
                raise InputError(f"example {self.name!r} takes no element options; got --option {name}={value}")
            return {}
        known = element_class(element).options
        return {**{k: v for k, v in self.options.items() if k in known}, **given}


def registry() -> dict[str, Example]:
    from . import dynamics, flying, statics, sze

    out = {}
    for mod in (statics, dynamics, flying, sze):
        for ex in mod.EXAMPLES:
            out[ex.name] = ex
    return out
