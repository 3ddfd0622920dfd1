"""The schema of a model file: value checkers, the top-level, geometry, material, load and analysis
keys, and the specs (:class:`ModelSpec`, :class:`AnalysisSpec`) that validation produces."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np

from ..errors import InputError
from .source import Source

ANALYSIS_TYPES = ("modal", "static", "nonlinear_static", "buckling", "dynamic")

if TYPE_CHECKING:
    from ..material import Section
    from ..mesh import Mesh
    from .runners import BlockRunner


#: rigid bodies and joints (flexplate.multibody)
MULTIBODY_TABLES = ("rigid_body", "joint")


#: the analysis types a file with rigid bodies and joints may hold (buckling is not available)
MULTIBODY_ANALYSES = ("dynamic", "nonlinear_static", "static", "modal")


JOINT_TYPES = ("spherical", "revolute", "fixed", "hinge")


OUTPUT_FORMATS = ("json", "csv", "vtu", "xdmf")


GEOMETRY_TYPES = ("rectangle", "mesh", "circle", "annulus", "lshape", "slit_annulus")


LOAD_TYPES = ("edge", "nodal_force", "nodal_moment", "gravity", "pressure", "slope_moment", "edge_moment")


EDGE_LETTERS = "FSCM"


SET_LETTERS = "FSC"


# -- value checkers -------------------------------------------------------------------
REQUIRED = object()


def _type_name(v) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array",
            dict: "a table"}.get(type(v), f"a {type(v).__name__}")


def _show(v) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


class Num:
    def __init__(self, allowed="a number", ok=lambda v: True):
        self.allowed, self.ok = allowed, ok

    def __call__(self, src, path, v):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise src.error(path, f"{_show(v)} is {_type_name(v)}, not a number; allowed: {self.allowed}")
        v = float(v)
        if not math.isfinite(v) or not self.ok(v):
            raise src.error(path, f"{_show(v)} is not allowed; allowed: {self.allowed}")
        return v


class Int:
    def __init__(self, lo=1, hi=None):
        self.lo, self.hi = lo, hi
        self.allowed = f"an integer >= {lo}" + (f" and <= {hi}" if hi is not None else "")

    def __call__(self, src, path, v):
        if isinstance(v, bool) or not isinstance(v, int):
            raise src.error(path, f"{_show(v)} is {_type_name(v)}; allowed: {self.allowed}")
        if v < self.lo or (self.hi is not None and v > self.hi):
            raise src.error(path, f"{v} is not allowed; allowed: {self.allowed}")
        return v


class Bool:
    def __call__(self, src, path, v):
        if not isinstance(v, bool):
            raise src.error(path, f"{_show(v)} is {_type_name(v)}; allowed: true or false")
        return v


class Str:
    def __init__(self, pattern=None, allowed="a string"):
        self.pattern, self.allowed = pattern, allowed

    def __call__(self, src, path, v):
        if not isinstance(v, str) or (self.pattern and not re.fullmatch(self.pattern, v)):
            raise src.error(path, f"{_show(v)} is not allowed; allowed: {self.allowed}")
        return v


class Choice:
    def __init__(self, *options, upper=False):
        self.options, self.upper = options, upper

    def __call__(self, src, path, v):
        w = v.upper() if self.upper and isinstance(v, str) else v
        if not isinstance(v, str) or w not in self.options:
            raise src.error(path, f"{_show(v)} is not allowed; allowed: {', '.join(map(repr, self.options))}")
        return w


class Vec3:
    def __call__(self, src, path, v):
        if not isinstance(v, list) or len(v) != 3:
            raise src.error(path, f"{_show(v)} is not allowed; allowed: an array of 3 numbers [x, y, z]")
        return tuple(Num("a finite number")(src, f"{path}[{i}]", x) for i, x in enumerate(v))


class NodeRef:
    def __call__(self, src, path, v):
        if isinstance(v, str) and v:
            return v
        if isinstance(v, list) and v:
            return tuple(Int(0)(src, f"{path}[{i}]", x) for i, x in enumerate(v))
        raise src.error(path, f"{_show(v)} is not allowed; allowed: a node-set name or a non-empty array of node indices")


class Formats:
    def __call__(self, src, path, v):
        if not isinstance(v, list):
            raise src.error(path, f"{_show(v)} is not allowed; allowed: an array of {', '.join(map(repr, OUTPUT_FORMATS))}")
        out = [Choice(*OUTPUT_FORMATS)(src, f"{path}[{i}]", x) for i, x in enumerate(v)]
        if len(set(out)) != len(out):
            raise src.error(path, "lists a format twice")
        return out


#: the arrays a state file may hold besides ``displacement`` (docs/results.md)
FIELD_NAMES = ("reaction_force", "fixed", "membrane_force", "bending_moment", "shear_force", "membrane_strain",
               "curvature", "stress_top",
               "stress_bottom", "von_mises_top", "von_mises_bottom", "strain_energy_density", "axis_1", "axis_2",
               "normal", "rotation")


class Fields:
    """``output_fields``: the arrays of the VTU/XDMF state files (``displacement`` always)."""

    def __call__(self, src, path, v):
        if not isinstance(v, list):
            raise src.error(path, f"{_show(v)} is not allowed; allowed: an array of {', '.join(map(repr, FIELD_NAMES))}")
        out = tuple(Choice(*FIELD_NAMES)(src, f"{path}[{i}]", x) for i, x in enumerate(v))
        if len(set(out)) != len(out):
            raise src.error(path, "lists a field twice")
        return out


class Stops:
    """Load factors a nonlinear path must hit exactly (``NewtonSettings.stops``)."""

    allowed = "an array of load factors > 0"

    def __call__(self, src, path, v):
        if not isinstance(v, list):
            raise src.error(path, f"{_show(v)} is not allowed; allowed: {self.allowed}")
        return tuple(Num("a load factor > 0", lambda x: x > 0)(src, f"{path}[{i}]", x) for i, x in enumerate(v))


class Coordinates:
    """A ``[boundary]`` entry as an array of coordinate names to fix (checked against the element in build)."""

    def __call__(self, src, path, v):
        if not v or not all(isinstance(x, str) and x for x in v):
            raise src.error(path, f"{_show(v)} is not allowed; allowed: a letter or a non-empty array of "
                            "coordinate names, e.g. [\"x\", \"z\"]")
        if len(set(v)) != len(v):
            raise src.error(path, "lists a coordinate twice")
        return tuple(v)


class Solver:
    def __call__(self, src, path, v):
        from ..solvers import BACKENDS

        return Choice(*BACKENDS)(src, path, v)


class ElementName:
    def __call__(self, src, path, v):
        from ..elements.base import ELEMENTS, element_class

        if not isinstance(v, str):
            raise src.error(path, f"{_show(v)} is {_type_name(v)}; allowed: an element name")
        try:
            element_class(v)
        except InputError:
            raise src.error(path, f"{v!r} is not a known element; allowed: {', '.join(sorted(ELEMENTS))}") from None
        return v


POSITIVE = Num("a number > 0", lambda v: v > 0)


FINITE = Num("a finite number")


NAME = Str(r"[A-Za-z0-9_.-]+", "a name of letters, digits, '_', '-', '.'")


# -- the schema -----------------------------------------------------------------------
TOP = {
    "title": (Str(), None),
    "element": (ElementName(), None),
    "thickness": (POSITIVE, REQUIRED),
    "subproblem": (Choice("transverse", "inplane", "full"), "transverse"),
    "drilling": (Num("a number >= 0 (the DKT's drilling stiffness factor; 0 fixes rz)", lambda v: v >= 0), None),
    "bending_strain": (Choice("eq2", "unit-edge"), None),
    "membrane": (Choice("cst", "andes"), None),
}


TOP_TABLES = ("geometry", "material", "boundary", "load", "analysis") + MULTIBODY_TABLES


def _geometry_schema():
    from ..meshgen import ALL_PATTERNS

    return {
        "rectangle": {"a": (POSITIVE, 1.0), "b": (POSITIVE, None), "nx": (Int(1, 4000), 8),
                      "ny": (Int(1, 4000), None), "pattern": (Choice(*ALL_PATTERNS), None)},
        "mesh": {"file": (Str(r".+", "a file name"), REQUIRED), "format": (Str(r".+", "a meshio format name"), None)},
        "circle": {"radius": (POSITIVE, 1.0), "size": (POSITIVE, REQUIRED),
                   "generator": (Choice("auto", "gmsh", "meshgen"), "auto")},
        "annulus": {"radius": (POSITIVE, 1.0), "inner_radius": (POSITIVE, 0.5), "size": (POSITIVE, REQUIRED)},
        "lshape": {"a": (POSITIVE, 1.0), "size": (POSITIVE, REQUIRED)},
        "slit_annulus": {"radius": (POSITIVE, 10.0), "inner_radius": (POSITIVE, 6.0), "n_radial": (Int(1, 4000), 10),
                         "n_theta": (Int(3, 4000), 80)},
    }


MATERIAL = {
    "E": (Num("E > 0", lambda v: v > 0), REQUIRED),
    "nu": (Num("-1 < nu < 0.5", lambda v: -1 < v < 0.5), REQUIRED),
    "rho": (Num("rho > 0", lambda v: v > 0), REQUIRED),
}


LOADS = {
    "edge": {"edge": (Str(r".+", "a node-set name"), REQUIRED), "force": (Vec3(), (0.0, 0.0, 0.0)),
             "moment": (Vec3(), (0.0, 0.0, 0.0))},
    "nodal_force": {"nodes": (NodeRef(), REQUIRED), "force": (Vec3(), REQUIRED)},
    "nodal_moment": {"nodes": (NodeRef(), REQUIRED), "moment": (Vec3(), REQUIRED), "follower": (Bool(), False)},
    "gravity": {"g": (Vec3(), (0.0, 0.0, -9.81))},
    "pressure": {"p": (FINITE, REQUIRED)},
    "slope_moment": {"nodes": (NodeRef(), REQUIRED), "moment": (FINITE, REQUIRED)},
    "edge_moment": {"edge": (Str(r".+", "a node-set name"), REQUIRED), "moment": (FINITE, REQUIRED)},
}


ANALYSIS_COMMON = {
    "name": (NAME, None),
    "subproblem": (Choice("transverse", "inplane", "full"), None),
    "output": (Formats(), ["json"]),
    "output_fields": (Fields(), None),
}


class Direction:
    allowed = "an array of 3 numbers [x, y, z], not all zero"

    def __call__(self, src, path, v):
        d = Vec3()(src, path, v)
        n = float(np.linalg.norm(d))
        if n == 0:
            raise src.error(path, f"{list(d)} is not allowed; allowed: {self.allowed}")
        return tuple(float(x) / n for x in d)


class SpinTable:
    """``spin = { rate = W, axis = [0, 0, 1], coriolis = true, n_steps = 4 }`` of a modal block:
    the modes of the plate spinning steadily at W [rad/s] about ``axis`` through the origin, seen
    in the co-rotating frame, about its centrifugally stretched equilibrium (with the spin
    softening; ``coriolis``: with the Coriolis coupling, ``analysis.modal.gyroscopic_modal``)."""

    schema = {"rate": (FINITE, REQUIRED), "axis": (Direction(), (0.0, 0.0, 1.0)), "coriolis": (Bool(), True),
              "n_steps": (Int(1, 100000), 4)}

    def __call__(self, src, path, v):
        if not isinstance(v, dict):
            raise src.error(path, f"{_show(v)} is not allowed; allowed: a table {{rate = W [rad/s], axis = [x, y, z], "
                            "coriolis = true, n_steps = 4}")
        return _fields(src, path, v, self.schema)


ANALYSES = {
    "modal": {"n_modes": (Int(1, 10000), 10), "kind": (Choice("transverse", "inplane", "any"), None),
              "shift": (FINITE, None), "rigid_tol": (POSITIVE, 1e-4), "dense_limit": (Int(0), 200),
              "solver": (Solver(), "auto"), "spin": (SpinTable(), None)},
    "static": {"solver": (Solver(), "auto")},
    "nonlinear_static": {"n_steps": (Int(1, 100000), 10), "target": (Num("a number > 0", lambda v: v > 0), 1.0),
                         "tol": (POSITIVE, 1e-9), "max_iter": (Int(1, 1000), 25), "max_cuts": (Int(0, 60), 10),
                         "line_search": (Bool(), True), "arc_length": (Bool(), False),
                         "arc_length_radius": (POSITIVE, None), "max_increments": (Int(1, 100000), 500),
                         "extrapolate": (Bool(), True), "stops": (Stops(), ()), "solver": (Solver(), "auto"),
                         "newton": (Choice("full", "modified"), "full"),
                         "contraction": (Num("a number in (0, 1)", lambda v: 0 < v < 1), 0.25)},
    "buckling": {"n_modes": (Int(1, 1000), 4), "solver": (Solver(), "auto")},
}


def _table(src, path, v, header=None):
    if not isinstance(v, dict):
        raise src.error(path, f"{_show(v)} is {_type_name(v)}; allowed: a table [{header or path}]")
    return v


def _fields(src, path, d: dict, schema: dict, also=()) -> dict:
    """Check ``d`` against ``schema`` {key: (checker, default)}; unknown keys are errors."""
    allowed = list(schema) + list(also)
    for k in d:
        if k not in allowed:
            raise src.error(f"{path}.{k}" if path else k,
                            f"unknown key {k!r}; allowed here: {', '.join(allowed)}")
    out = {}
    for k, (check, default) in schema.items():
        p = f"{path}.{k}" if path else k
        if k in d:
            out[k] = check(src, p, d[k])
        elif default is REQUIRED:
            raise src.error(path, f"missing key {k!r} ({check.allowed if hasattr(check, 'allowed') else 'required'})")
        else:
            out[k] = default
    return out


def _typed(src, path, d, schemas: dict, kinds, what) -> tuple[str, dict]:
    if "type" not in d:
        raise src.error(path, f"missing key 'type'; allowed: {', '.join(map(repr, kinds))}")
    kind = Choice(*kinds)(src, f"{path}.type", d["type"])
    return kind, schemas.get(kind, {})


# -- validated document ----------------------------------------------------------------
@dataclass
class AnalysisSpec:
    index: int
    path: str
    type: str
    name: str
    subproblem: str
    output: list
    settings: dict
    runner: BlockRunner | None = None  # the block's own runner (dynamic blocks, files with bodies and joints)
    #: the arrays of the state files besides the displacement (None: all of them)
    output_fields: tuple | None = None


@dataclass
class ModelSpec:
    """A validated model file, and (after :func:`build`) its mesh, models and loads."""

    source: Source
    folder: Path
    title: str | None
    element: str | None
    thickness: float
    subproblem: str
    geometry: dict
    material: dict
    boundary: dict
    loads: list
    analyses: list
    mesh: Mesh = cast("Mesh", None)  # set by build()
    section: Section = cast("Section", None)  # set by build()
    element_name: str = cast(str, None)  # set by build()
    load_terms: list = field(default_factory=list)
    models: dict = field(default_factory=dict)
    resume: bool = False  # flexplate run --resume: dynamic blocks continue from their checkpoints
    drilling: float | None = None  # DKT: element option "drilling" (None: the element's default)
    bending_strain: str | None = None  # DKT: element option "bending_strain" (None: Eq. 2)
    membrane: str | None = None  # DKT: element option "membrane" (None: the CST of Sec. 2)

    def new_model(self, subproblem: str, extra_fixed=()):
        """A new Model of a sub-problem: the [boundary] letters, its coordinate lists, and ``extra_fixed``."""
        from ..model import EDGE_NAMES, Model

        letters = {k: v for k, v in self.boundary.items() if isinstance(v, str)}
        bc = "".join(letters.get(e, "F") for e in EDGE_NAMES)
        sets = {k: v for k, v in letters.items() if k not in EDGE_NAMES}
        extra = [(int(n), name) for k, names in self.boundary.items() if not isinstance(names, str)
                 for n in self.mesh.node_set(k) for name in names]
        options = {k: v for k, v in (("drilling", self.drilling), ("bending_strain", self.bending_strain),
                                     ("membrane", self.membrane)) if v is not None}
        return Model(self.mesh, self.element_name, self.section, bc, subproblem,
                     extra_fixed=tuple(extra) + tuple(extra_fixed), node_set_bcs=sets, element_options=options)

    def model(self, subproblem: str):
        """The Model of a sub-problem (built once)."""
        if subproblem not in self.models:
            self.models[subproblem] = self.new_model(subproblem)
        return self.models[subproblem]


# -- dynamic analyses ---------------------------------------------------------------------
class Points:
    """Plate-plane points ``[x, y]``: one (``single``: also ``[x, y]`` alone) or an array of them."""

    def __init__(self, single=False):
        self.single = single
        self.allowed = ("[x, y] or an array of [x, y] points" if single else "an array of [x, y] points")

    def __call__(self, src, path, v):
        if self.single and isinstance(v, list) and len(v) == 2 and not any(isinstance(x, list) for x in v):
            v, path_of = [v], (lambda i: path)
        else:
            path_of = (lambda i: f"{path}[{i}]")
        if not isinstance(v, list) or not v or not all(isinstance(p, list) for p in v):
            raise src.error(path, f"{_show(v)} is not allowed; allowed: {self.allowed}")
        out = []
        for i, p in enumerate(v):
            if len(p) != 2:
                raise src.error(path_of(i), f"{_show(p)} is not allowed; allowed: a point [x, y] in the plate plane")
            out.append(tuple(Num("a finite number")(src, f"{path_of(i)}[{k}]", x) for k, x in enumerate(p)))
        return tuple(out)


class RigidVelocityTable:
    """``initial_velocity = {omega = [...], v = [...], origin = [...]}`` (a rigid velocity),
    ``{mode = k, amplitude = A, kind = "any"}`` (the k-th elastic mode of the block's model,
    scaled to a largest nodal translation speed A [m/s]), or both keys together (their sum).

    The result has ``omega``, ``v``, ``origin`` (default ``[0, 0, 0]``) and, with ``mode``, also
    ``mode``, ``amplitude`` and ``kind``."""

    schema = {"omega": (Vec3(), (0.0, 0.0, 0.0)), "v": (Vec3(), (0.0, 0.0, 0.0)),
              "origin": (Vec3(), (0.0, 0.0, 0.0))}
    modal_schema = {"mode": (Int(1, 10000), None),
                    "amplitude": (Num("a number > 0 (the largest nodal translation speed [m/s])", lambda x: x > 0),
                                  None),
                    "kind": (Choice("transverse", "inplane", "any"), "any")}

    def __call__(self, src, path, v):
        if not isinstance(v, dict):
            raise src.error(path, f"{_show(v)} is not allowed; allowed: a table {{omega = [wx, wy, wz], "
                            "v = [vx, vy, vz], origin = [x, y, z]} or {mode = k, amplitude = A [m/s], "
                            "kind = 'any'}")
        out = _fields(src, path, v, {**self.schema, **self.modal_schema})
        mode = {k: out.pop(k) for k in self.modal_schema}
        if mode["mode"] is None:
            for k in ("amplitude", "kind"):
                if k in v:
                    raise src.error(f"{path}.{k}", f"{k} applies to a modal initial velocity only: give mode = k "
                                    "(the k-th elastic mode, 1-based) with it")
            return out
        if mode["amplitude"] is None:
            raise src.error(path, "missing key 'amplitude' (a modal initial velocity needs its size: the largest "
                            "nodal translation speed [m/s] of the mode's velocity field, > 0)")
        return {**out, **mode}


class Pair:
    allowed = "an array of 2 numbers >= 0 [alpha, beta]"

    def __call__(self, src, path, v):
        if not isinstance(v, list) or len(v) != 2:
            raise src.error(path, f"{_show(v)} is not allowed; allowed: {self.allowed}")
        return tuple(Num("a number >= 0", lambda x: x >= 0)(src, f"{path}[{i}]", x) for i, x in enumerate(v))


#: at most this many time steps in one block (a typo of 1e-5 for 1e-2)
MAX_STEPS = 10_000_000


def _dynamic_schema():
    from dataclasses import fields

    from ..analysis.dynamic import DynamicSettings

    d = {f.name: f.default for f in fields(DynamicSettings) if f.name not in ("dt", "t_end")}
    return {
        "dt": (POSITIVE, REQUIRED),
        "t_end": (POSITIVE, REQUIRED),
        "rho_inf": (Num("0 <= rho_inf <= 1", lambda v: 0.0 <= v <= 1.0), None),
        "method": (Choice("generalized-alpha", "newmark"), d["method"]),
        "tol": (POSITIVE, d["tol"]),
        "max_iter": (Int(1, 1000), d["max_iter"]),
        "max_cuts": (Int(0, 60), d["max_cuts"]),
        "rayleigh": (Pair(), tuple(d["rayleigh"])),
        "save_every": (Int(1), d["save_every"]),
        "solver": (Solver(), d["solver"]),
        "energy_tol": (POSITIVE, d["energy_tol"]),
        "energy_step_tol": (POSITIVE, d["energy_step_tol"]),
        "velocity_tol": (POSITIVE, d["velocity_tol"]),
        "predictor": (Choice("acceleration", "velocity"), d["predictor"]),
        "newton": (Choice("full", "modified"), d["newton"]),
        "scheme": (Choice("generalized-alpha", "energy-momentum", "energy-conserving"), d["scheme"]),
        "gravity": (Vec3(), None),
        "initial_velocity": (RigidVelocityTable(), None),
        "pin": (Points(single=True), ()),
        "load_factor": (Choice("constant", "ramp"), "constant"),
        "ramp_time": (POSITIVE, None),
        "record_nodes": (Points(), ()),
        "checkpoint_every": (Int(1), 50),
    }
