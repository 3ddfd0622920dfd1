"""TOML model files: validate, build and run (``flexplate run model.toml``).

The format is described in ``docs/model-format.md``. In short::

    title = "clamped circular plate"
    element = "dkt-batoz"          # optional: default_triangle(mesh) / "ancf-tp" on quads
    thickness = 0.01
    subproblem = "transverse"      # transverse | inplane | full
    drilling = 0.01                # optional, DKT only: drilling stiffness factor (0 fixes rz)

    [geometry]                     # type = rectangle | mesh | circle | annulus | lshape
    type = "mesh"
    file = "disk.msh"              # relative to the model file

    [material]
    E = 1.0
    nu = 0.3
    rho = 1.0

    [boundary]                     # edges x0 y0 x1 y1: F S C M; other node sets: F S C;
    boundary = "C"                 # or an array of coordinate names to fix, e.g. x0 = ["x", "z"]

    [[load]]                       # edge | nodal_force | nodal_moment | gravity | pressure | slope_moment
                                   # | edge_moment
    type = "pressure"
    p = 1.0

    [[analysis]]                   # modal | static | nonlinear_static | buckling | dynamic
    type = "modal"
    n_modes = 6
    output = ["json", "csv", "vtu"]

Everything is checked before any computation starts: the schema (unknown keys,
types, ranges), then the model it builds (mesh file, node-set names, element
and mesh compatibility, restrained static problems, loads the element
provides, optional packages the outputs need). Every error is a
:class:`ModelFileError` naming the file, the line and the key path, e.g.
``plate.toml:9: material.nu: 0.5 is not allowed; allowed: -1 < nu < 0.5``.

Dynamic analyses (``type = "dynamic"``: time integration by
``analysis.dynamic.integrate``, checkpoints and ``--resume``) with rigid
bodies and joints (``[[rigid_body]]``, ``[[joint]]``: ``flexplate.multibody``,
prescribed body motions such as a hub spun up about an axis) plug in at
:func:`dynamics_hook`. With bodies and joints, ``nonlinear_static``,
``static`` and ``modal`` blocks run on the same ``Multibody``
(``analysis.constrained``: ``equilibrium``, ``system_modal``; :class:`MultibodyBlock`).
"""

from __future__ import annotations

import math
import os
import zipfile
import re
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import AnalysisFailure, FlexplateError, InputError

ANALYSIS_TYPES = ("modal", "static", "nonlinear_static", "buckling", "dynamic")
#: rigid bodies and joints (flexplate.multibody)
MULTIBODY_TABLES = ("rigid_body", "joint")
#: the analysis types a file with rigid bodies and joints may hold (buckling is not available)
MULTIBODY_ANALYSES = ("dynamic", "nonlinear_static", "static", "modal")
JOINT_TYPES = ("spherical", "revolute", "fixed", "hinge")
OUTPUT_FORMATS = ("json", "csv", "vtu", "xdmf")
GEOMETRY_TYPES = ("rectangle", "mesh", "circle", "annulus", "lshape")
LOAD_TYPES = ("edge", "nodal_force", "nodal_moment", "gravity", "pressure", "slope_moment", "edge_moment")
EDGE_LETTERS = "FSCM"
SET_LETTERS = "FSC"


class ModelFileError(InputError):
    """An error in a model file, with its file, line and key path."""


# -- key paths and their lines ----------------------------------------------------
_BARE = r"[A-Za-z0-9_-]+"
_KEYPART = rf'(?:{_BARE}|"(?:[^"\\]|\\.)*"|\'[^\']*\')'
_DOTTED = rf"{_KEYPART}(?:\s*\.\s*{_KEYPART})*"
_HEADER_RE = re.compile(rf"^\s*(\[\[|\[)\s*({_DOTTED})\s*(\]\]|\])")
_KEY_RE = re.compile(rf"^\s*({_DOTTED})\s*=")


def _split_dotted(text: str) -> list[str]:
    parts = re.findall(_KEYPART, text)
    return [p[1:-1] if p[:1] in "\"'" else p for p in parts]


def _scan_value(rest: str, depth: int, in_string: str | None):
    """Bracket depth and open multi-line string after scanning ``rest``."""
    i = 0
    while i < len(rest):
        if in_string:
            j = rest.find(in_string, i)
            if j < 0:
                return depth, in_string
            i, in_string = j + 3, None
            continue
        ch = rest[i]
        if rest.startswith('"""', i) or rest.startswith("'''", i):
            in_string = rest[i : i + 3]
            i += 3
        elif ch == '"':
            i += 1
            while i < len(rest) and rest[i] != '"':
                i += 2 if rest[i] == "\\" else 1
            i += 1
        elif ch == "'":
            j = rest.find("'", i + 1)
            i = len(rest) if j < 0 else j + 1
        elif ch == "#":
            break
        else:
            if ch in "[{":
                depth += 1
            elif ch in "]}":
                depth -= 1
            i += 1
    return max(depth, 0), in_string


def key_lines(text: str) -> dict[str, int]:
    """Map every key path of a TOML text to its (1-based) line.

    Paths are dotted, with array-of-tables indices: ``material.nu``,
    ``analysis[1].n_modes``, ``geometry`` (the table header's line).
    Keys inside inline tables and the elements of arrays map to the line
    of the key that holds them (see :func:`line_of`).
    """
    lines: dict[str, int] = {}
    counts: dict[str, int] = {}
    current = ""
    depth, in_string = 0, None

    def resolve(parts):
        path = ""
        for p in parts:
            path = f"{path}.{p}" if path else p
            if path in counts:
                path = f"{path}[{counts[path] - 1}]"
        return path

    for no, line in enumerate(text.splitlines(), start=1):
        if in_string or depth:
            depth, in_string = _scan_value(line, depth, in_string)
            continue
        m = _HEADER_RE.match(line)
        if m:
            parts = _split_dotted(m.group(2))
            parent = resolve(parts[:-1])
            base = f"{parent}.{parts[-1]}" if parent else parts[-1]
            if m.group(1) == "[[":
                counts[base] = counts.get(base, 0) + 1
                current = f"{base}[{counts[base] - 1}]"
                lines.setdefault(base, no)
            else:
                current = base
            lines.setdefault(current, no)
            continue
        m = _KEY_RE.match(line)
        if m:
            parts = _split_dotted(m.group(1))
            path = current
            for p in parts:
                path = f"{path}.{p}" if path else p
                lines.setdefault(path, no)
            depth, in_string = _scan_value(line[m.end():], 0, None)
    return lines


def line_of(lines: dict[str, int], path: str) -> int | None:
    """Line of ``path``, or of its nearest parent that has one."""
    while path:
        if path in lines:
            return lines[path]
        m = re.match(r"^(.*)(\[\d+\]|\.[^.\[\]]+)$", path)
        if not m:
            break
        path = m.group(1)
    return None


@dataclass
class Source:
    """A model file's name, text and key lines: makes located errors."""

    name: str
    text: str = ""
    lines: dict = field(default_factory=dict)

    def _located(self, path: str, message: str) -> str:
        line = line_of(self.lines, path) if path else None
        where = f"{self.name}:{line}" if line else self.name
        return f"{where}: {path}: {message}" if path else f"{where}: {message}"

    def error(self, path: str, message: str) -> ModelFileError:
        return ModelFileError(self._located(path, message))

    def failure(self, path: str, message: str) -> AnalysisFailure:
        """A run-time failure of the analysis at ``path`` (exit status 1), located like an error."""
        return AnalysisFailure(self._located(path, message))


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
        from .solvers import BACKENDS

        return Choice(*BACKENDS)(src, path, v)


class ElementName:
    def __call__(self, src, path, v):
        from .elements.base import ELEMENTS, element_class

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
}
TOP_TABLES = ("geometry", "material", "boundary", "load", "analysis") + MULTIBODY_TABLES


def _geometry_schema():
    from .meshgen import ALL_PATTERNS

    return {
        "rectangle": {"a": (POSITIVE, 1.0), "b": (POSITIVE, None), "nx": (Int(1, 4000), 8),
                      "ny": (Int(1, 4000), None), "pattern": (Choice(*ALL_PATTERNS), None)},
        "mesh": {"file": (Str(r".+", "a file name"), REQUIRED), "format": (Str(r".+", "a meshio format name"), None)},
        "circle": {"radius": (POSITIVE, 1.0), "size": (POSITIVE, REQUIRED),
                   "generator": (Choice("auto", "gmsh", "meshgen"), "auto")},
        "annulus": {"radius": (POSITIVE, 1.0), "inner_radius": (POSITIVE, 0.5), "size": (POSITIVE, REQUIRED)},
        "lshape": {"a": (POSITIVE, 1.0), "size": (POSITIVE, REQUIRED)},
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
                         "extrapolate": (Bool(), True), "stops": (Stops(), ()), "solver": (Solver(), "auto")},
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
    runner: object = None  # dynamics: the callable returned by dynamics_hook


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
    mesh: object = None
    section: object = None
    element_name: str | None = None
    load_terms: list = field(default_factory=list)
    models: dict = field(default_factory=dict)
    resume: bool = False  # flexplate run --resume: dynamic blocks continue from their checkpoints
    drilling: float | None = None  # DKT: element option "drilling" (None: the element's default)

    def new_model(self, subproblem: str, extra_fixed=()):
        """A new Model of a sub-problem: the [boundary] letters, its coordinate lists, and ``extra_fixed``."""
        from .model import EDGE_NAMES, Model

        letters = {k: v for k, v in self.boundary.items() if isinstance(v, str)}
        bc = "".join(letters.get(e, "F") for e in EDGE_NAMES)
        sets = {k: v for k, v in letters.items() if k not in EDGE_NAMES}
        extra = [(int(n), name) for k, names in self.boundary.items() if not isinstance(names, str)
                 for n in self.mesh.node_set(k) for name in names]
        options = {} if self.drilling is None else {"drilling": self.drilling}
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

    from .analysis.dynamic import DynamicSettings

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
        "gravity": (Vec3(), None),
        "initial_velocity": (RigidVelocityTable(), None),
        "pin": (Points(single=True), ()),
        "load_factor": (Choice("constant", "ramp"), "constant"),
        "ramp_time": (POSITIVE, None),
        "record_nodes": (Points(), ()),
        "checkpoint_every": (Int(1), 50),
    }


def _fingerprint(doc: dict, block: dict) -> str:
    """What a checkpoint depends on: the document without titles and other analyses, and the
    block without ``t_end`` (a resumed run may go further), its outputs and checkpoint interval."""
    import hashlib
    import json

    base = {k: v for k, v in doc.items() if k not in ("analysis", "title")}
    blk = {k: v for k, v in block.items() if k not in ("t_end", "output", "checkpoint_every")}
    return hashlib.sha256(json.dumps([base, blk], sort_keys=True, default=str).encode()).hexdigest()


def _nearest_nodes(mesh, points, src, path, single=False):
    lo, hi = mesh.nodes.min(axis=0), mesh.nodes.max(axis=0)
    tol = 1e-9 * max(mesh.size)
    out = []
    for i, p in enumerate(points):
        pp = path if single and len(points) == 1 else f"{path}[{i}]"
        if np.any(np.asarray(p) < lo - tol) or np.any(np.asarray(p) > hi + tol):
            raise src.error(pp, f"{list(p)} lies outside the plate's bounding box [{lo[0]:g}, {hi[0]:g}] x "
                            f"[{lo[1]:g}, {hi[1]:g}]")
        n = int(np.argmin(np.linalg.norm(mesh.nodes - np.asarray(p), axis=1)))
        if n in out:
            raise src.error(pp, f"{list(p)} selects node {n} again (points nearest the same node)")
        out.append(n)
    return out


# -- rigid bodies and joints ------------------------------------------------------------------
class Inertia:
    """Principal moments of inertia ``[J1, J2, J3]`` about the centre of mass, along the body axes."""

    allowed = ("three principal moments [J1, J2, J3] > 0 [kg m^2] about the centre of mass, with "
               "J_i <= J_j + J_k (triangle inequality)")

    def __call__(self, src, path, v):
        if not isinstance(v, list) or len(v) != 3:
            raise src.error(path, f"{_show(v)} is not allowed; allowed: {self.allowed}")
        J = tuple(Num("a number > 0 [kg m^2]", lambda x: x > 0)(src, f"{path}[{i}]", x) for i, x in enumerate(v))
        for i in range(3):
            j, k = [m for m in range(3) if m != i]
            if J[i] > (J[j] + J[k]) * (1 + 1e-12):
                raise src.error(path, f"{list(J)} is not allowed; allowed: {self.allowed} (here J{i + 1} = {J[i]:g} "
                                f"> J{j + 1} + J{k + 1} = {J[j] + J[k]:g})")
        return J


class Orientation:
    """Body axes: a rotation matrix given by rows ``[[...], [...], [...]]`` (its columns are the body
    axes in global components) or a rotation vector ``[rx, ry, rz]`` [rad]."""

    allowed = ("a rotation matrix as 3 rows [[r11, r12, r13], [r21, r22, r23], [r31, r32, r33]] (orthonormal to "
               "1e-6, det = +1) or a rotation vector [rx, ry, rz] [rad]")

    def __call__(self, src, path, v):
        from .rotations import expmap

        if isinstance(v, list) and len(v) == 3 and not any(isinstance(x, list) for x in v):
            psi = np.array([Num("a finite number")(src, f"{path}[{i}]", x) for i, x in enumerate(v)])
            return expmap(psi[None])[0]
        if not (isinstance(v, list) and len(v) == 3 and all(isinstance(r, list) and len(r) == 3 for r in v)):
            raise src.error(path, f"{_show(v)} is not allowed; allowed: {self.allowed}")
        R = np.array([[Num("a finite number")(src, f"{path}[{i}][{j}]", x) for j, x in enumerate(r)]
                      for i, r in enumerate(v)])
        err = float(np.abs(R.T @ R - np.eye(3)).max())
        if err > 1e-6 or np.linalg.det(R) < 0:
            why = f"R^T R differs from I by {err:.3g}" if err > 1e-6 else "det = -1 (a reflection)"
            raise src.error(path, f"{_show(v)} is not a rotation ({why}); allowed: {self.allowed}")
        U, _, Vt = np.linalg.svd(R)
        return U @ Vt  # the nearest rotation (exact to round-off)


class Prescribed:
    """``prescribed = { spin = { axis, rate, spin_up, origin }, velocity = [vx, vy, vz] }``."""

    spin_schema = {"axis": (Direction(), REQUIRED), "rate": (FINITE, REQUIRED),
                   "spin_up": (Num("a time >= 0 [s]", lambda x: x >= 0), 0.0), "origin": (Vec3(), None)}
    schema = {"spin": (None, None), "velocity": (Vec3(), None)}
    allowed = ("a table {spin = {axis = [x, y, z], rate = W, spin_up = T}, velocity = [vx, vy, vz]} "
               "(one or both)")

    def __call__(self, src, path, v):
        if not isinstance(v, dict):
            raise src.error(path, f"{_show(v)} is not allowed; allowed: {self.allowed}")
        for k in v:
            if k not in self.schema:
                raise src.error(f"{path}.{k}", f"unknown key {k!r}; allowed here: {', '.join(self.schema)}")
        if not v:
            raise src.error(path, f"an empty table prescribes nothing; allowed: {self.allowed}")
        out = {"spin": None, "velocity": (0.0, 0.0, 0.0)}
        if "velocity" in v:
            out["velocity"] = Vec3()(src, f"{path}.velocity", v["velocity"])
        if "spin" in v:
            sp_ = v["spin"]
            if not isinstance(sp_, dict):
                raise src.error(f"{path}.spin", f"{_show(sp_)} is not allowed; allowed: a table {{axis = [x, y, z], "
                                "rate = W [rad/s], spin_up = T [s], origin = [x, y, z]}")
            out["spin"] = _fields(src, f"{path}.spin", sp_, self.spin_schema)
        return out


RIGID_BODY = {
    "name": (NAME, REQUIRED),
    "mass": (Num("a mass > 0 [kg]", lambda v: v > 0), REQUIRED),
    "inertia": (Inertia(), REQUIRED),
    "position": (Vec3(), (0.0, 0.0, 0.0)),
    "orientation": (Orientation(), None),
    "prescribed": (Prescribed(), None),
}
_ENDS = {"node": (Points(single=True), None), "body": (Str(r".+", "a [[rigid_body]] name"), None),
         "point": (Vec3(), None), "ground": (Vec3(), None),
         "other_body": (Str(r".+", "a [[rigid_body]] name"), None), "other_point": (Vec3(), None)}
JOINTS = {
    "spherical": _ENDS,
    "revolute": {"body": (Str(r".+", "a [[rigid_body]] name"), REQUIRED), "point": (Vec3(), (0.0, 0.0, 0.0)),
                 "axis": (Direction(), REQUIRED), "ground": (Vec3(), None),
                 "other_body": (Str(r".+", "a [[rigid_body]] name"), None), "other_point": (Vec3(), None)},
    "fixed": {"node": (Points(single=True), None), "node_set": (Str(r".+", "a node-set name"), None),
              "body": (Str(r".+", "a [[rigid_body]] name"), REQUIRED)},
    # a triangle's node (or each node of a set) hinged to body about axis (global, initial)
    "hinge": {"node": (Points(single=True), None), "node_set": (Str(r".+", "a node-set name"), None),
              "body": (Str(r".+", "a [[rigid_body]] name"), REQUIRED), "axis": (Direction(), REQUIRED)},
}


def _array_of_tables(doc, src, key):
    raw = doc.get(key, [])
    if not isinstance(raw, list):
        raise src.error(key, f"must be an array of tables [[{key}]]")
    return [_table(src, f"{key}[{i}]", t, f"[{key}]") for i, t in enumerate(raw)]


def _rigid_bodies(doc, src) -> list:
    bodies = []
    for i, t in enumerate(_array_of_tables(doc, src, "rigid_body")):
        p = f"rigid_body[{i}]"
        b = _fields(src, p, t, RIGID_BODY)
        if b["name"] in [x["name"] for x in bodies]:
            raise src.error(f"{p}.name", f"{b['name']!r} is used by an earlier rigid body; names must be unique")
        if b["orientation"] is None:
            b["orientation"] = np.eye(3)
        b["path"] = p
        bodies.append(b)
    return bodies


def _joints(doc, src, bodies) -> list:
    names = [b["name"] for b in bodies]
    prescribed = {b["name"] for b in bodies if b["prescribed"] is not None}
    out = []
    for j, t in enumerate(_array_of_tables(doc, src, "joint")):
        p = f"joint[{j}]"
        kind, schema = _typed(src, p, t, JOINTS, JOINT_TYPES, "joint")
        d = {"type": kind, "path": p, **_fields(src, p, t, schema, also=("type",))}
        for key in ("body", "other_body"):
            if d.get(key) is not None and d[key] not in names:
                allowed = f"the [[rigid_body]] names {', '.join(map(repr, names))}" if names else \
                    "a [[rigid_body]] name (this file has none)"
                raise src.error(f"{p}.{key}", f"unknown body {d[key]!r}; allowed: {allowed}")
        if d.get("other_body") is not None and d["other_body"] == d.get("body"):
            raise src.error(f"{p}.other_body", f"{d['other_body']!r} is the joint's first body too; a joint "
                            "joins two different ends")
        if d.get("other_body") is not None and d.get("body") is None:
            raise src.error(f"{p}.other_body", "other_body needs body (the first body of the joint)")
        for pt, owner in (("point", "body"), ("other_point", "other_body")):
            if d.get(pt) is not None and d.get(owner) is None and kind != "revolute":
                raise src.error(f"{p}.{pt}", f"{pt} is a point of {owner} (in its body axes); this joint has no "
                                f"{owner}")
        if kind == "spherical":
            ends = [k for k in ("node", "body", "ground", "other_body") if d[k] is not None]
            if len(ends) != 2:
                raise src.error(p, f"a spherical joint joins two ends; this one names {len(ends)} "
                                f"({', '.join(ends) or 'none'}); allowed: two of node = [x, y], body = \"name\" "
                                "(with point = [sx, sy, sz] in body axes), ground = [x, y, z], other_body")
            if d["body"] is not None and d["other_body"] is not None and d["point"] is None:
                raise src.error(p, "a spherical joint between two bodies needs point (on body, in its axes)")
            if d["node"] is not None and len(d["node"]) != 1:
                raise src.error(f"{p}.node", "a joint end is one node: [x, y]")
        elif kind == "revolute":
            if d["ground"] is not None and d["other_body"] is not None:
                raise src.error(f"{p}.other_body", "a revolute joint joins body to the ground or to other_body, "
                                "not both")
            if d["other_point"] is not None and d["other_body"] is None:
                raise src.error(f"{p}.other_point", "other_point is a point of other_body; this joint has none")
        else:
            if (d["node"] is None) == (d["node_set"] is None):
                verb = "welds" if kind == "fixed" else "hinges"
                raise src.error(p, f"a {kind} joint {verb} plate nodes to body: give node = [x, y] or node_set = "
                                "\"name\" (e.g. \"x0\": every node of an edge), one of them")
            if d["node"] is not None and len(d["node"]) != 1:
                raise src.error(f"{p}.node", "node is one point [x, y]; use node_set for several nodes")
        # a joint needs a free end: between prescribed bodies and the ground it holds nothing
        fixed_ends = [d.get("body") in prescribed, (d.get("other_body") in prescribed) if d.get("other_body")
                      else (kind not in ("fixed", "hinge") and d.get("node") is None)]
        if kind not in ("fixed", "hinge") and all(fixed_ends):
            raise src.error(f"{p}.body", f"both ends of the joint are prescribed or ground (body "
                            f"{d['body']!r} is prescribed); the joint holds nothing: remove it")
        out.append(d)
    return out


def _theta(spin, t):
    """Angle, rate and angular acceleration of a prescribed spin: the smooth spin-up of the hub example,
    rate W (s - sin(2 pi s)/(2 pi)) with s = t/T up to T = spin_up, then the constant rate W."""
    W, T = spin["rate"], spin["spin_up"]
    if t < T:
        s = t / T
        return (W * T * (s * s / 2 + (np.cos(2 * np.pi * s) - 1) / (4 * np.pi**2)),
                W * (s - np.sin(2 * np.pi * s) / (2 * np.pi)), W / T * (1 - np.cos(2 * np.pi * s)))
    return W * T / 2 + W * (t - T), W, 0.0


def body_motion(body: dict, t: float):
    """The prescribed rigid motion of a body at t: centre x, axes R, v, omega, a, alpha.

    ``velocity`` translates uniformly; ``spin`` turns about ``axis`` (global) through ``origin``
    (default: the body's initial centre, carried along by the translation)."""
    from .rotations import expmap

    pr = body["prescribed"]
    x0, R0 = np.asarray(body["position"], float), np.asarray(body["orientation"], float)
    vel = np.asarray(pr["velocity"], float)
    if pr["spin"] is None:
        return x0 + vel * t, R0, vel, np.zeros(3), np.zeros(3), np.zeros(3)
    sp_ = pr["spin"]
    n = np.asarray(sp_["axis"], float)
    o = x0 if sp_["origin"] is None else np.asarray(sp_["origin"], float)
    ang, rate, acc = _theta(sp_, t)
    Q = expmap((n * ang)[None])[0]
    r = Q @ (x0 - o)
    w, al = rate * n, acc * n
    return (o + vel * t + r, Q @ R0, vel + np.cross(w, r), w, np.cross(al, r) + np.cross(w, np.cross(w, r)), al)


class DynamicRunner:
    """Validated ``type = "dynamic"`` blocks, with the file's rigid bodies and joints, and their runs.

    ``check(spec, a)`` is called by :func:`build` (the model-level checks, before anything
    runs), ``runner(spec, a, out, progress)`` by :func:`run`.
    """

    def __init__(self, bodies=(), joints=()):
        self.blocks = {}
        self.prepared = {}
        self.bodies = list(bodies)
        self.joints = list(joints)
        self.groups = {}  # per block: (joint table, indices into Multibody.joints, reported end) per [[joint]]
        self.modes = {}  # per block with a modal initial velocity: the mode's data (the JSON's initial_mode)

    def validate(self, doc, src, i, block):
        p = f"analysis[{i}]"
        s = _fields(src, p, block, _dynamic_schema(), also=("type", *ANALYSIS_COMMON))
        if s["method"] == "newmark" and s["rho_inf"] is not None:
            raise src.error(f"{p}.rho_inf", "rho_inf applies to method = 'generalized-alpha' only (Newmark's "
                            "average acceleration has no parameter)")
        if s["rho_inf"] is None:
            s["rho_inf"] = 1.0
        n = int(round(s["t_end"] / s["dt"]))
        if n < 1 or abs(n * s["dt"] - s["t_end"]) > 1e-9 * s["t_end"]:
            raise src.error(f"{p}.t_end", f"{s['t_end']!r} is not allowed; allowed: a whole number of time steps "
                            f"dt = {s['dt']!r} (e.g. {max(n, 1) * s['dt']:.12g})")
        if n > MAX_STEPS:
            raise src.error(f"{p}.dt", f"{n} time steps is too many; allowed: at most {MAX_STEPS}")
        if s["load_factor"] == "ramp" and s["ramp_time"] is None:
            raise src.error(f"{p}.load_factor", "'ramp' needs ramp_time (the time [s] over which the loads grow "
                            "from 0 to 1)")
        if s["load_factor"] == "constant" and s["ramp_time"] is not None:
            raise src.error(f"{p}.ramp_time", "ramp_time is allowed only with load_factor = 'ramp'")
        if s["load_factor"] == "ramp" and not doc.get("load"):
            raise src.error(f"{p}.load_factor", "a ramp scales the [[load]] tables; this file has none")
        iv = s["initial_velocity"]
        if iv is not None and "mode" in iv and (self.bodies or self.joints) and iv["kind"] != "any":
            raise src.error(f"{p}.initial_velocity.kind", f"{iv['kind']!r} is not allowed with rigid bodies and "
                            "joints (the modes of the whole system are not sorted by kind); allowed: 'any'")
        s["n_steps"] = n
        s["fingerprint"] = _fingerprint(doc, block)
        self.blocks[i] = s

    def block(self, src, p, kind, settings, block):
        """The runner of a nonlinear_static, static or modal block of a file with rigid bodies
        and joints (:class:`MultibodyBlock`)."""
        r = MultibodyBlock(self)
        r.validate(src, p, kind, settings, block)
        return r

    # -- model-level checks ---------------------------------------------------------
    def check(self, spec, a):
        from .analysis.dynamic import rigid_velocity

        src, s, p = spec.source, self.blocks[a.index], a.path
        mesh = spec.mesh
        pins = _nearest_nodes(mesh, s["pin"], src, f"{p}.pin", single=True) if s["pin"] else []
        where = "element" if spec.element else "geometry"
        try:
            probe = spec.new_model(a.subproblem)
            names = [probe.element.dof_names[k] for k in probe.element.position_dofs]
            model = spec.new_model(a.subproblem, [(n, d) for n in pins for d in names])
            model.kernel  # noqa: B018  (ANCF: parallelogram cells)
            fixed = model.fixed_mask
        except FlexplateError as exc:
            raise src.error(where if " needs a " in str(exc) else "boundary", str(exc)) from None
        record = _nearest_nodes(mesh, s["record_nodes"], src, f"{p}.record_nodes") if s["record_nodes"] else []
        v0 = None
        if s["initial_velocity"] is not None:
            iv = s["initial_velocity"]
            v0 = rigid_velocity(model, model.q0, iv["omega"], iv["v"], iv["origin"])
            scale = max(float(np.abs(v0).max()), 1e-300)
            bad = np.nonzero(fixed & (np.abs(model.reduction.to_plate(v0)) > 1e-9 * scale))[0]
            if bad.size:
                nd = model.kernel.n_dofs_per_node
                names = sorted({model.kernel.dof_names[k % nd] for k in bad})
                why = ""
                if getattr(model.kernel, "rotation_dofs", None) is not None and "rz" in names:
                    why = (" (drilling = 0 fixes the DKT's drilling rotation rz: a spin about the plate normal "
                           "needs drilling > 0)")
                raise src.error(f"{p}.initial_velocity", f"the rigid velocity moves fixed coordinates {names} "
                                f"of {len(set(bad // nd))} node(s){why}; a rigid initial velocity must vanish at "
                                "the supports and pins (e.g. origin at the pin and v = [0, 0, 0])")
        _check_loads(src, model, spec.load_terms)
        _check_output_packages(src, p, a.output)
        from .solvers import resolve

        try:
            resolve(s["solver"])
        except InputError as exc:
            raise src.error(f"{p}.solver", str(exc)) from None
        modal_iv = v0 is not None and "mode" in s["initial_velocity"]
        system = prescribed = None
        if not (self.bodies or self.joints):
            if modal_iv:  # the modal part (zero on the fixed coordinates), added to the rigid one
                dv, self.modes[a.index] = _modal_velocity(src, f"{p}.initial_velocity", model,
                                                          s["initial_velocity"], s["solver"])
                v0 = v0 + dv
        else:
            system, v0, prescribed = self._multibody(spec, a, model, v0)
            if modal_iv:  # a mode of plate, bodies and joints together: it satisfies the joints
                dv, self.modes[a.index] = _system_modal_velocity(src, f"{p}.initial_velocity", system,
                                                                 s["initial_velocity"], [b["name"] for b in self.bodies])
                v0 = v0 + dv
        self.prepared[a.index] = (model, pins, record, v0, system, prescribed)

    # -- rigid bodies and joints ------------------------------------------------------
    def _multibody(self, spec, a, model, v0, s=None):
        """The block's Multibody (bodies, joints, loads, gravity), its initial velocity and the
        prescribed motions, with every check of the ends against the mesh and the supports.

        ``s``: the block's ``gravity``, ``load_factor``, ``ramp_time``, ``rayleigh`` and
        ``initial_velocity`` (default: the validated dynamic block)."""
        from . import multibody as mb

        src, p = spec.source, a.path
        s = self.blocks[a.index] if s is None else s
        if a.subproblem != "full":
            raise src.error(f"{p}.subproblem" if f"{p}.subproblem" in src.lines else "subproblem",
                            f"{a.subproblem!r} is not allowed with rigid bodies and joints; allowed: 'full' (the "
                            "joints move the plate in 3-D)")
        el, mesh = model.kernel, spec.mesh
        nd = el.n_dofs_per_node
        fixed = model.fixed_mask.reshape(-1, nd)
        X = el.node_translations(model.q0)
        index = {b["name"]: k for k, b in enumerate(self.bodies)}
        bodies = []
        for b in self.bodies:
            try:
                bodies.append(mb.RigidBody(b["mass"], b["inertia"], b["position"], b["orientation"]))
            except InputError as exc:
                raise src.error(b["path"], str(exc)) from None
        scale = max(max(mesh.size), max([float(np.abs(b["position"]).max()) for b in self.bodies] + [0.0]), 1e-300)

        def world(k, s_):
            B = self.bodies[k]
            return np.asarray(B["position"], float) + np.asarray(B["orientation"], float) @ np.asarray(s_, float)

        def local(k, x):
            B = self.bodies[k]
            return tuple(np.asarray(B["orientation"], float).T @ (np.asarray(x, float) - np.asarray(B["position"])))

        def plate_nodes(d):
            jp = d["path"]
            if d.get("node_set") is not None:
                if d["node_set"] not in mesh.node_sets:
                    raise src.error(f"{jp}.node_set", f"unknown node set {d['node_set']!r}; this mesh has "
                                    f"{', '.join(sorted(mesh.node_sets))}")
                return [int(n) for n in mesh.node_set(d["node_set"])], f"{jp}.node_set"
            return _nearest_nodes(mesh, d["node"], src, f"{jp}.node", single=True), f"{jp}.node"

        def check_free(nodes, where, coords):
            for n in nodes:
                bad = [el.dof_names[c] for c in coords if fixed[n, c]]
                if bad:
                    raise src.error(where, f"node {n} at {X[n].tolist()} has fixed coordinates {bad} ([boundary] or "
                                    "pin); a joint on it would be redundant: remove the support or the joint")

        def coincide(where, xa, xb, what, hint="omit point to place it at the other end"):
            gap = float(np.linalg.norm(np.asarray(xa) - np.asarray(xb)))
            if gap > 1e-9 * scale:
                raise src.error(where, f"the joint's ends are {gap:.6g} m apart in the initial configuration "
                                f"({what}); a joint must be assembled: its ends must coincide ({hint})")

        joints, used, groups = [], {}, []
        pos = list(el.position_dofs)
        rot = getattr(el, "rotation_dofs", None)
        for d in self.joints:
            jp, kind = d["path"], d["type"]
            first = len(joints)
            end = ("body", index[d["body"]]) if d.get("body") is not None else None
            if kind in ("fixed", "hinge"):
                k = index[d["body"]]
                nodes, where = plate_nodes(d)
                what = "a fixed joint" if kind == "fixed" else "a hinge"
                if rot is None and kind == "hinge" and "x_z" not in el.dof_names:
                    ax = np.asarray(d["axis"], float)
                    normal = model.mesh.frame[:, 2]
                    if abs(ax @ normal) > 1e-9 * np.linalg.norm(ax):
                        raise src.error(f"{jp}.axis", f"axis = {d['axis']!r} is not allowed for element {el.name!r}: "
                                        "its nodes carry the in-plane gradients only; allowed: an axis in the plate "
                                        f"plane (normal to {normal.round(12).tolist()})")
                if rot is not None and "rz" in model.element.fixed_names(model.subproblem, model.element_options):
                    raise src.error(f"{jp}.type", f"{what} turns its nodes about the plate normal, but element "
                                    f"{el.name!r} has its drilling rotation rz fixed (drilling = 0); allowed: "
                                    "drilling > 0 (the default is 1)")
                check_free(nodes, where, range(nd))
                for n in nodes:
                    if n in used:
                        raise src.error(where, f"node {n} is {'welded' if kind == 'fixed' else 'joined'} by "
                                        f"{used[n]} already")
                    used[n] = jp
                    joints.append(mb.Fixed(n, k) if kind == "fixed" else mb.Hinge(n, k, tuple(d["axis"])))
            elif kind == "spherical":
                ends = []
                if d["node"] is not None:
                    nodes, where = plate_nodes(d)
                    check_free(nodes, where, pos)
                    ends.append(("node", mb.PlateNode(nodes[0]), X[nodes[0]], f"node {nodes[0]} at "
                                 f"{X[nodes[0]].tolist()}"))
                if d["ground"] is not None:
                    ends.append(("ground", mb.Ground(d["ground"]), np.asarray(d["ground"]), f"ground {list(d['ground'])}"))
                if d["body"] is not None:
                    k = index[d["body"]]
                    # no point: the body point where the other end (node or ground) is
                    s_ = d["point"] if d["point"] is not None else local(k, ends[0][2])
                    ends.append(("body", mb.BodyPoint(k, tuple(s_)), world(k, s_),
                                 f"body {d['body']!r} point {[round(float(c), 12) for c in s_]}"))
                if d["other_body"] is not None:
                    k2 = index[d["other_body"]]
                    s2 = d["other_point"] if d["other_point"] is not None else local(k2, ends[0][2])
                    ends.append(("other_body", mb.BodyPoint(k2, tuple(s2)), world(k2, s2),
                                 f"other_body {d['other_body']!r} point {[round(float(c), 12) for c in s2]}"))
                (_, A, xa, wa), (_, B, xb, wb) = ends
                coincide(jp, xa, xb, f"{wa} and {wb}")
                joints.append(mb.Spherical(A, B))
                if end is None:
                    end = ("node", nodes[0]) if d["node"] is not None else ("body", index[d["other_body"]])
            else:
                k = index[d["body"]]
                xp = world(k, d["point"])
                other, other_point = None, None
                if d["other_body"] is not None:
                    other = index[d["other_body"]]
                    other_point = d["other_point"] or local(other, xp)
                    coincide(jp, xp, world(other, other_point), f"body {d['body']!r} point {list(d['point'])} and "
                             f"other_body {d['other_body']!r} point {list(other_point)}",
                             "omit other_point to place it at body's point")
                elif d["ground"] is not None:
                    coincide(jp, xp, d["ground"], f"body {d['body']!r} point {list(d['point'])} and ground "
                             f"{list(d['ground'])}", "omit ground: the default is where body's point starts")
                joints.append(mb.Revolute(k, tuple(d["point"]), tuple(d["axis"]), other,
                                          None if other_point is None else tuple(other_point)))
            groups.append((d, list(range(first, len(joints))), end))
        self.groups[a.index] = groups
        load_factor = None
        if s["load_factor"] == "ramp":
            T = s["ramp_time"]
            load_factor = lambda t: min(t / T, 1.0)  # noqa: E731
        presc = {k for k, b in enumerate(self.bodies) if b["prescribed"] is not None}
        try:
            spin = s.get("spin")
            system = mb.Multibody(model, bodies, joints, loads=[t for _, t in spec.load_terms], gravity=s["gravity"],
                                  load_factor=load_factor, rayleigh=s["rayleigh"], prescribed_bodies=presc,
                                  spin=None if spin is None else (spin["rate"], tuple(spin["axis"])))
        except InputError as exc:
            raise src.error("joint", str(exc)) from None
        # initial velocity: the rigid field on the plate and on every body that is not prescribed
        v = np.zeros(system.n)
        if v0 is not None:
            iv = s["initial_velocity"]
            v[: system.n_plate] = v0
            w, vo, o = (np.asarray(iv[k], float) for k in ("omega", "v", "origin"))
            for k, b in enumerate(self.bodies):
                if k not in presc:
                    x = np.asarray(b["position"], float)
                    v[system.body_slice(k)] = system.body_motion(k, x, b["orientation"], vo + np.cross(w, x - o), w)[1]
        base = system.q0

        def prescribed(t):
            q, vv, aa = base.copy(), np.zeros(system.n), np.zeros(system.n)
            for k in presc:
                x, R, vel, w, acc, al = body_motion(self.bodies[k], t)
                sl = system.body_slice(k)
                q[sl], vv[sl], aa[sl] = system.body_motion(k, x, R, vel, w, acc, al)
            return q, vv, aa

        return system, v, (prescribed if presc else None)

    # -- the run -------------------------------------------------------------------------
    def _resume_state(self, spec, a, n_dofs, ckpt, meta):
        """On --resume: the step of a checkpoint written by this same block, or 0 (none yet)."""
        import json

        src, s = spec.source, self.blocks[a.index]
        if not ckpt.exists():
            return 0
        try:
            info = json.loads(meta.read_text())
            d = np.load(ckpt)
            step, n_q = int(d["step"]), int(d["q"].shape[0])
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            raise src.error(f"{a.path}.type", f"--resume: the checkpoint {ckpt} (or {meta.name}) cannot be read "
                            f"({type(exc).__name__}); delete it to start over") from None
        # the checkpoint's own fingerprint (its content), else its side file's
        stored = str(d["tag"]) if "tag" in d.files else info.get("fingerprint")
        if stored != s["fingerprint"] or info.get("fingerprint") != s["fingerprint"] or n_q != n_dofs:
            raise src.error(f"{a.path}.type", f"--resume: {ckpt.name} was written by a different model or block "
                            "(only t_end, output and checkpoint_every may change); run without --resume to "
                            "start over")
        if step > s["n_steps"]:
            raise src.error(f"{a.path}.t_end", f"--resume: the checkpoint is at t = {step * s['dt']:.6g} s, beyond "
                            f"t_end = {s['t_end']!r}")
        return step

    def __call__(self, spec, a, out, prog):
        from .analysis.dynamic import DynamicsError, DynamicSettings, integrate
        from .io import write_json
        from .post import vtk

        s = self.blocks[a.index]
        model, pins, record, v0, system, prescribed = self.prepared[a.index]
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        settings = DynamicSettings(dt=s["dt"], t_end=s["n_steps"] * s["dt"], rho_inf=s["rho_inf"],
                                   method=s["method"], tol=s["tol"], max_iter=s["max_iter"], max_cuts=s["max_cuts"],
                                   rayleigh=s["rayleigh"], save_every=s["save_every"], solver=s["solver"],
                                   energy_tol=s["energy_tol"], energy_step_tol=s["energy_step_tol"])
        ckpt, meta = out / f"{a.name}.ckpt", out / f"{a.name}.ckpt.json"
        n_plate = model.kernel.n_dofs
        start = self._resume_state(spec, a, n_plate if system is None else system.n, ckpt, meta) if spec.resume else 0
        if not spec.resume and ckpt.exists():
            ckpt.unlink()  # a plain run starts over: no stale checkpoint for a later --resume
        if not (spec.resume and start):
            write_json(meta, {"model": spec.source.name, "analysis": a.name, "fingerprint": s["fingerprint"]})
        load_factor = None
        if s["load_factor"] == "ramp":
            T = s["ramp_time"]
            load_factor = lambda t: min(t / T, 1.0)  # noqa: E731
        prog.total, prog.done = s["n_steps"], start
        t0 = time.perf_counter()
        failure = None
        try:
            res = integrate(model if system is None else system, settings, v0=v0,
                            loads=[t for _, t in spec.load_terms], gravity=s["gravity"], load_factor=load_factor,
                            prescribed=prescribed, progress=lambda t: prog.step(f"t = {t:.6g} s"),
                            checkpoint=ckpt, checkpoint_every=s["checkpoint_every"], resume=spec.resume,
                            checkpoint_tag=s["fingerprint"])
        except DynamicsError as exc:
            if exc.result is None:
                raise
            failure, res = str(exc), exc.result  # write every step that converged, then report
        seconds = time.perf_counter() - t0
        el = model.kernel
        k_saved = list(range(0, len(res.t), s["save_every"]))[: len(res.q)]
        E = res.energy
        P, L = np.array(res.momentum), np.array(res.angular_momentum)
        plate_q = [q[:n_plate] for q in res.q]
        names = [b["name"] for b in self.bodies] if system is not None else []
        rows, residual = [], 0.0
        for j, k in enumerate(k_saved):
            x = el.node_translations(plate_q[j])
            body_cols, joint_cols = [], []
            if system is not None:
                body_cols = [float(c) for b in range(len(names)) for c in res.q[j][system.body_slice(b)]]
                if res.frames[j] is not None:
                    system.set_state(res.frames[j])  # the DKT's triads of that state
                con = system.constraints(res.q[j], float(res.t[k]))
                r = float(np.abs(con[0]).max()) if con is not None else 0.0
                residual = max(residual, r)
                joint_cols = [r]
            rows.append((float(res.t[k]), float(res.kinetic[k]), float(res.strain[k]), float(res.gravity[k]),
                         float(E[k]), *map(float, P[k]), *map(float, L[k]), int(res.iterations[k]),
                         *[float(c) for n in record for c in x[n]], *body_cols, *joint_cols))
        header = (["t", "kinetic", "strain", "gravity", "energy", "px", "py", "pz", "Lx", "Ly", "Lz",
                   "newton_iterations"] + [f"node{n}_{c}" for n in record for c in "xyz"]
                  + [f"{b}_{c}" for b in names for c in ("x", "y", "z", "d1x", "d1y", "d1z", "d2x", "d2y", "d2z",
                                                            "d3x", "d3y", "d3z")]
                  + (["joint_residual"] if system is not None else []))
        released = float(res.gravity[0] - min(res.gravity))
        drift = float(np.abs(E - E[0]).max())
        X0 = el.node_translations(model.q0)
        doc = {**_header(spec, a, model),
               "settings": {k: s[k] for k in ("dt", "t_end", "rho_inf", "method", "tol", "max_iter", "max_cuts",
                                              "rayleigh", "save_every", "solver", "gravity", "load_factor",
                                              "ramp_time", "checkpoint_every", "energy_tol", "energy_step_tol")},
               "coefficients": dict(zip(("alpha_m", "alpha_f", "gamma", "beta"), settings.coefficients())),
               "initial_velocity": s["initial_velocity"], "initial_mode": self.modes.get(a.index),
               "n_steps": s["n_steps"], "resumed_from_step": start or None,
               "seconds": round(seconds, 3),
               "pins": [{"node": n, "position": X0[n].tolist()} for n in pins],
               "record_nodes": [{"node": n, "position": X0[n].tolist(),
                                 "final_position": el.node_translations(plate_q[-1])[n].tolist()} for n in record],
               "energy": {"initial": float(E[0]), "final": float(E[-1]), "max_drift": drift,
                          "gravity_released": released,
                          "balance": drift / released if released > 0 else None,
                          "work": float(res.work[-1]), "scale": float(res.energy_scale),
                          "created_max": float(res.energy_balance.max()),
                          "created_note": "max of (E - E0 - W) / scale, W the work of loads, supports and damping; "
                                          "the run stops above energy_tol",
                          "kinetic_final": float(res.kinetic[-1]), "strain_final": float(res.strain[-1]),
                          "gravity_final": float(res.gravity[-1]),
                          "note": "kinetic + strain + gravity; the work of [[load]] tables is not included"},
               "momentum": {"initial": P[0].tolist(), "final": P[-1].tolist()},
               "angular_momentum": {"initial": L[0].tolist(), "final": L[-1].tolist()},
               "newton_iterations": {"max": int(max(res.iterations)), "total": int(sum(res.iterations))},
               "final_displacement": vtk.displacements(model, plate_q[-1]),
               "status": "failed" if failure else "completed"}
        if failure:
            doc["error"] = failure
        if system is not None:
            doc["rigid_bodies"] = [
                {"name": b["name"], "mass": b["mass"], "inertia": list(b["inertia"]),
                 "prescribed": b["prescribed"] is not None,
                 "initial": {"position": list(map(float, res.q[0][system.body_slice(k)][:3])),
                             "axes": res.q[0][system.body_slice(k)][3:].reshape(3, 3).T.tolist()},
                 "final": {"position": list(map(float, res.q[-1][system.body_slice(k)][:3])),
                           "axes": res.q[-1][system.body_slice(k)][3:].reshape(3, 3).T.tolist()}}
                for k, b in enumerate(self.bodies)]
            doc["joints"] = {"count": len(self.joints), "constraint_equations": int(system.n_constraints),
                             "max_residual": residual,
                             "note": "max |Phi| over the saved states (positions: m; axes: dimensionless)"}
        times = [res.t[k] for k in k_saved]
        files = _write(out, a, doc, lambda: _csv(rows, header),
                       lambda _p, fmt: vtk.write_series(out, a.name, model, plate_q, times, fmt))
        files += [str(Path(f).relative_to(out)) for f in (ckpt, meta)]
        summary = {"name": a.name, "type": a.type, "files": files,
                   "t_end": float(res.t[-1]), "steps": len(res.t) - 1, "energy_drift": drift,
                   "energy_balance": doc["energy"]["balance"], "resumed_from_step": start or None}
        if failure:
            raise AnalysisFailure(f"{failure}; the {len(res.t) - 1} steps to t = {res.t[-1]:.6g} s are written",
                                  summary)
        bal = f", energy balance {doc['energy']['balance']:.3g} of the potential released" if released > 0 else ""
        lines = [f"{a.name}: dynamic ({s['method']}, rho_inf = {s['rho_inf']:g}), {len(res.t) - 1} steps of "
                 f"dt = {s['dt']:g} s to t = {res.t[-1]:.6g} s"
                 + (f" (resumed at step {start})" if start else "")
                 + f", max |E - E0| = {drift:.3g} J{bal}"]
        return summary, lines


def _modal_velocity(src, path, model, iv, solver):
    """The modal part of ``initial_velocity = {mode = k, amplitude = A, kind = ...}``: the k-th
    elastic mode (1-based, among the modes of ``kind``) of the block's model (its supports and
    pins), ``modal(model, ModalSettings(n_modes=k, kind=...)).shapes[:, k - 1]``, scaled so that
    the largest nodal translation speed is A [m/s], its largest translation component positive.

    Returns the coordinate velocity and the mode's data for the JSON (``initial_mode``)."""
    from .analysis.modal import ModalSettings, modal

    k, A, kind = iv["mode"], iv["amplitude"], iv["kind"]
    of = "" if kind == "any" else f" {kind}"
    if kind != "any" and model.subproblem not in ("full", kind):
        raise src.error(f"{path}.kind", f"{kind!r} modes do not exist in the {model.subproblem!r} sub-problem; "
                        f"allowed: {model.subproblem!r} or 'any'")
    if k > model.n_free:
        raise src.error(f"{path}.mode", f"{k} is not allowed; the block's model (its supports and pins) has "
                        f"{model.n_free} free coordinates, hence fewer than {k} elastic{of} modes (allowed: mode <= "
                        f"the number of its elastic{of} modes)")
    try:
        r = modal(model, ModalSettings(n_modes=k, kind=None if kind == "any" else kind, solver=solver))
    except InputError as exc:
        raise src.error(f"{path}.mode", f"the block's model has no modes: {exc}") from None
    if len(r.omega) < k:
        raise src.error(f"{path}.mode", f"{k} is not allowed; the block's model (its supports and pins) has only "
                        f"{len(r.omega)} elastic{of} mode(s) (allowed: mode <= {len(r.omega)})"
                        if r.omega.size else f"{k} is not allowed; the block's model has no elastic{of} modes")
    phi = r.shapes[:, k - 1]
    v, node = _scaled_to_speed(phi, model.kernel.node_translations(phi), A)
    if v is None:
        raise src.error(f"{path}.mode", f"mode {k} moves no node (rotations only): it cannot be scaled to a "
                        "nodal translation speed")
    omega = float(r.omega[k - 1])
    info = {"mode": k, "kind": r.kind[k - 1], "omega": omega, "f": omega / (2 * np.pi),
            "period": 2 * np.pi / omega if omega > 0 else None, "amplitude": A, "node": node,
            "displacement_amplitude": A / omega if omega > 0 else None,
            "note": "velocity A phi / max_n |u_n(phi)|: A the largest nodal translation speed [m/s] (at node); "
                    "linear free vibration u = v0 sin(omega t) / omega"}
    return v, info


def _scaled_to_speed(phi, u, A):
    """``phi`` scaled so that the fastest row of its translations ``u`` (n, 3) moves at speed A,
    the largest translation component positive; and that row. ``(None, None)`` if nothing moves."""
    speed = np.linalg.norm(u, axis=1)
    at = int(np.argmax(speed))
    if not speed[at] > 0:
        return None, None
    c = u.flat[int(np.argmax(np.abs(u)))]
    return phi * (A / speed[at]) * (1.0 if c > 0 else -1.0), at


def _system_modal_velocity(src, path, system, iv, body_names):
    """The modal part of ``initial_velocity = {mode = k, amplitude = A}`` in a file with rigid bodies
    and joints: the k-th elastic mode of the whole constrained system about its unloaded reference
    state (``system_modal(system, system.q0)``; it satisfies ``G phi = 0``), scaled so that the
    largest translation speed of a plate node or a body's centre is A [m/s], its largest translation
    component positive. Returns the system velocity and the mode's data (``initial_mode``)."""
    from .analysis.constrained import SystemModalSettings, system_modal

    k, A = iv["mode"], iv["amplitude"]
    try:
        r = system_modal(system, system.q0, None, SystemModalSettings(n_modes=k, load_factor=0.0))
    except FlexplateError as exc:
        raise src.error(f"{path}.mode", f"the block's system has no modes: {exc}") from None
    if len(r.omega) < k:
        raise src.error(f"{path}.mode", f"{k} is not allowed; the block's system (plate, bodies and joints) has "
                        f"only {len(r.omega)} elastic mode(s) about its reference state (allowed: mode <= "
                        f"{len(r.omega)})" if r.omega.size else
                        f"{k} is not allowed; the block's system has no elastic modes about its reference state")
    omega = float(r.omega[k - 1])
    if not np.isfinite(omega):
        raise src.error(f"{path}.mode", f"mode {k} of the block's system is unstable about its reference state "
                        f"(omega^2 = {float(r.omega2[k - 1]):.6g}); allowed: a stable mode")
    phi = r.shapes[:, k - 1]
    n = system.n_plate
    u = np.vstack([system.model.kernel.node_translations(phi[:n])]
                  + [phi[system.body_slice(i)][:3][None] for i in range(len(body_names))])
    v, at = _scaled_to_speed(phi, u, A)
    if v is None:
        raise src.error(f"{path}.mode", f"mode {k} translates no plate node and no body's centre (rotations "
                        "only): it cannot be scaled to a translation speed")
    n_nodes = u.shape[0] - len(body_names)
    where = {"node": at} if at < n_nodes else {"body": body_names[at - n_nodes]}
    info = {"mode": k, "kind": "any", "omega": omega, "f": omega / (2 * np.pi), "period": 2 * np.pi / omega,
            "amplitude": A, **where, "displacement_amplitude": A / omega,
            "note": "velocity A phi / max |u(phi)| over the plate nodes and the bodies' centres: phi the k-th elastic "
                    "mode of plate, bodies and joints together about the unloaded reference state (it satisfies "
                    "the joints), A the largest translation speed [m/s]; linear free vibration "
                    "u = v0 sin(omega t) / omega"}
    return v, info


# -- statics and modes of files with rigid bodies and joints -----------------------------------
#: extra keys of the nonlinear_static, static and modal blocks of a file with rigid bodies and joints
MULTIBODY_BLOCK = {"gravity": (Vec3(), None)}
#: the factorizations of the constrained (saddle-point) solves: scipy's SuperLU
CONSTRAINED_SOLVERS = ("auto", "scipy")
#: a body's 12 coordinates: CSV column suffixes
BODY_COLUMNS = ("x", "y", "z", "d1x", "d1y", "d1z", "d2x", "d2y", "d2z", "d3x", "d3y", "d3z")


def _body_increment(system, k, q, dq):
    """Translation of the centre and small rotation vector of body k in an increment ``dq``
    at ``q``: ``delta d_i = theta x d_i``, so ``theta = 1/2 sum_i d_i x delta d_i``."""
    s = system.body_slice(k)
    d, dd = q[s][3:].reshape(3, 3), dq[s][3:].reshape(3, 3)
    return dq[s][:3], 0.5 * sum(np.cross(d[i], dd[i]) for i in range(3))


class MultibodyBlock:
    """A ``nonlinear_static``, ``static`` or ``modal`` block of a file with rigid bodies and
    joints: the file's ``Multibody``, built and checked as for a dynamic block (bodies with a
    ``prescribed`` motion held at their initial pose, t = 0), run by ``analysis.constrained``.

    - ``nonlinear_static``: :func:`~flexplate.analysis.constrained.equilibrium` by load
      control with the block's ``NewtonSettings``;
    - ``static``: the constrained problem linearized about the reference state, one Newton
      step from it: ``[[K0, G0^T], [G0, 0]] [u, mu] = [f, 0]`` (a mechanism such as a
      pendulum, whose stiffness is the weight it carries, is singular there: an error
      pointing to nonlinear_static);
    - ``modal``: :func:`~flexplate.analysis.constrained.system_modal` about the equilibrium
      under the block's ``gravity`` and the file's ``[[load]]`` tables at load factor 1
      (default ``NewtonSettings``), or about the reference state when nothing loads the
      free coordinates.

    The block's ``gravity = [gx, gy, gz]`` weighs the plate and the bodies (as in a dynamic
    block); ``[[load]]`` tables act on the plate. ``check(spec, a)`` is called by
    :func:`build`, ``runner(spec, a, out, progress)`` by :func:`run`.
    """

    def __init__(self, dyn: DynamicRunner):
        self.dyn = dyn
        self.given = set()
        self.prepared = None

    def validate(self, src, p, kind, settings, block):
        """The keys the block gives (the hook has refused the combinations not available)."""
        self.given = set(block)

    # -- model-level checks ---------------------------------------------------------
    def check(self, spec, a):
        from .analysis.constrained import external_load

        src, p = spec.source, a.path
        where = "element" if spec.element else "geometry"
        try:
            model = spec.new_model(a.subproblem)
            model.kernel  # noqa: B018  (ANCF: parallelogram cells)
            model.fixed_mask  # noqa: B018
        except FlexplateError as exc:
            raise src.error(where if " needs a " in str(exc) else "boundary", str(exc)) from None
        _check_output_packages(src, p, a.output)
        s = {"gravity": a.settings["gravity"], "load_factor": "constant", "ramp_time": None,
             "rayleigh": (0.0, 0.0), "initial_velocity": None,
             "spin": a.settings.get("spin") if a.type == "modal" else None}
        system, _, _ = self.dyn._multibody(spec, a, model, None, s)
        _check_loads(src, model, spec.load_terms)
        if a.type != "modal" and not spec.load_terms and s["gravity"] is None:
            raise src.error(f"{a.path}.type", f"a {a.type} analysis needs loads; add [[load]] tables, or gravity = "
                            "[gx, gy, gz] to the block (it weighs the rigid bodies too)")
        loaded = bool(np.any(external_load(system)))
        if a.type != "modal" and not loaded:
            raise src.error(f"{a.path}.type", f"the loads do nothing on the free coordinates of the "
                            f"{a.subproblem!r} sub-problem (the plate's and those of the rigid bodies not prescribed)")
        self.prepared = (model, system, loaded)

    # -- results -----------------------------------------------------------------------
    def _system_info(self, system):
        return {"coordinates": int(system.n), "free_coordinates": int((~system.fixed).sum()),
                "constraint_equations": int(system.n_constraints),
                "rigid_bodies": len(self.dyn.bodies), "joints": len(self.dyn.joints)}

    def _bodies(self, system, q):
        from .rotations import logmap

        q0, out = system.q0, []
        for k, b in enumerate(self.dyn.bodies):
            s = system.body_slice(k)
            R0, R = q0[s][3:].reshape(3, 3).T, q[s][3:].reshape(3, 3).T
            out.append({"name": b["name"], "mass": b["mass"], "inertia": list(b["inertia"]),
                        "prescribed": b["prescribed"] is not None,
                        "initial": {"position": q0[s][:3].tolist(), "axes": R0.tolist()},
                        "final": {"position": q[s][:3].tolist(), "axes": R.tolist()},
                        "displacement": (q[s][:3] - q0[s][:3]).tolist(), "rotation": logmap(R @ R0.T).tolist()})
        return out

    def _reactions(self, system, a, q, mu):
        """Per [[joint]]: what it exerts on its body (force, and moment about the body's centre of
        mass ``sum_i d_i x F_di``) or, without a body, on its plate node (force), from the
        generalized constraint force ``-G^T mu`` of its rows; and its multipliers."""
        rows = system.joint_rows()
        G = system.constraints(q, 0.0)[1].tocsr()
        el = system.model.kernel
        pos = np.array(el.position_dofs)
        out = []
        for d, idx, end in self.dyn.groups[a.index]:
            R = np.concatenate([rows[i] for i in idx])
            r = -(G[R].T @ mu[R])
            if end[0] == "body":
                s = system.body_slice(end[1])
                dk, Fd = q[s][3:].reshape(3, 3), r[s][3:].reshape(3, 3)
                item = {"on": f"body {self.dyn.bodies[end[1]]['name']!r}", "force": r[s][:3].tolist(),
                        "moment": sum(np.cross(dk[i], Fd[i]) for i in range(3)).tolist()}
            else:
                item = {"on": f"node {end[1]}", "force": r[end[1] * el.n_dofs_per_node + pos].tolist(), "moment": None}
            out.append({"joint": d["path"], "type": d["type"], **item, "multipliers": mu[R].tolist()})
        return out

    @staticmethod
    def _equilibrium(system, settings, prog):
        from .analysis.constrained import equilibrium

        return equilibrium(system, settings, progress=lambda lam: prog.step(f"load factor {lam:.4g}"))

    # -- the runs ----------------------------------------------------------------------
    def __call__(self, spec, a, out, prog):
        return {"nonlinear_static": self._nonlinear, "static": self._static, "modal": self._modal}[a.type](
            spec, a, Path(out), prog)

    def _nonlinear(self, spec, a, out, prog):
        from .analysis.nonlinear import NewtonSettings
        from .post import vtk

        model, system, _ = self.prepared
        eq = self._equilibrium(system, NewtonSettings(**{k: v for k, v in a.settings.items() if k != "gravity"}),
                               prog)
        n = system.n_plate
        lam = [float(v) for v in eq.load_factors]
        plate = [q[:n] for q in eq.states]
        umax = [float(np.linalg.norm(vtk.displacements(model, q), axis=1).max()) for q in plate]
        iters = [len(h) for h in eq.residuals]
        residual = []
        for q, frames in zip(eq.states, eq.frames):
            if frames is not None:
                system.set_state(frames)  # the DKT's triads of that state (the final one last)
            con = system.constraints(q, 0.0)
            residual.append(float(np.abs(con[0]).max(initial=0.0)) if con is not None else 0.0)
        names = [b["name"] for b in self.dyn.bodies]
        doc = {**_header(spec, a, model), "system": self._system_info(system), "load_factors": lam,
               "max_displacement": umax, "iterations": iters, "final_displacement": vtk.displacements(model, plate[-1]),
               "rigid_bodies": self._bodies(system, eq.q),
               "joints": {"count": len(self.dyn.joints), "constraint_equations": self._system_info(system)[
                   "constraint_equations"], "max_residual": max(residual),
                   "reactions": self._reactions(system, a, eq.q, eq.mu),
                   "note": "reactions on the final state: force [N] and moment [N m] about the body's centre of "
                           "mass that the joint exerts on its body (without a body: force on its plate node), "
                           "global axes; multipliers in the constraint rows' units"}}
        rows = [(k, lam[k], umax[k], iters[k], *[float(c) for b in range(len(names)) for c in
                                                 eq.states[k][system.body_slice(b)]], residual[k])
                for k in range(len(lam))]
        header = (["step", "load_factor", "max_displacement", "iterations"]
                  + [f"{b}_{c}" for b in names for c in BODY_COLUMNS] + ["joint_residual"])
        files = _write(out, a, doc, lambda: _csv(rows, header),
                       lambda p, fmt: vtk.write_series(p.parent, a.name, model, plate, lam, fmt))
        return ({"name": a.name, "type": a.type, "files": files, "load_factors": lam},
                [f"{a.name}: nonlinear static with {len(names)} rigid bodies and {len(self.dyn.joints)} joints, "
                 f"{len(lam) - 1} increments to load factor {lam[-1]:.6g}, max |u| = {umax[-1]:.6g} m, joint "
                 f"residual {max(residual):.3g}"])

    def _static(self, spec, a, out, prog):

        from .analysis.constrained import SingularSystemError, linear_equilibrium
        from .post import vtk

        model, system, _ = self.prepared
        q0 = system.q0
        try:
            u, mu = linear_equilibrium(system)
        except SingularSystemError:
            # (run() keeps 200 characters of it)
            raise RuntimeError("the constrained linear static problem is singular: a mechanism without stiffness in "
                               "the unloaded reference state (a pendulum's stiffness is the weight it carries); use "
                               "type = 'nonlinear_static'") from None
        prog.step("linear solve")
        n = system.n_plate
        d = vtk.increment_displacements(model, u[:n])
        P = spec.mesh.points
        bodies = []
        for k, b in enumerate(self.dyn.bodies):
            du, theta = _body_increment(system, k, q0, u)
            bodies.append({"name": b["name"], "mass": b["mass"], "inertia": list(b["inertia"]),
                           "prescribed": b["prescribed"] is not None,
                           "position": q0[system.body_slice(k)][:3].tolist(), "displacement": du.tolist(),
                           "rotation": theta.tolist()})
        doc = {**_header(spec, a, model), "system": self._system_info(system),
               "max_displacement": float(np.linalg.norm(d, axis=1).max()), "displacement": d,
               "rigid_bodies": bodies,
               "joints": {"count": len(self.dyn.joints),
                          "constraint_equations": self._system_info(system)["constraint_equations"],
                          "reactions": self._reactions(system, a, q0, mu),
                          "note": "linear: reactions in the reference state, force [N] and moment [N m] about the "
                                  "body's centre of mass that the joint exerts on its body (without a body: force on "
                                  "its plate node), global axes; multipliers in the constraint rows' units"}}
        files = _write(out, a, doc,
                       lambda: _csv([(i, *map(float, P[i]), *map(float, d[i])) for i in range(len(P))],
                                    ["node", "x", "y", "z", "ux", "uy", "uz"]),
                       lambda p, fmt: [vtk.write_point_data(p, spec.mesh, {"displacement": d}, fmt)])
        return ({"name": a.name, "type": a.type, "files": files, "max_displacement": doc["max_displacement"]},
                [f"{a.name}: linear static with {len(bodies)} rigid bodies and {len(self.dyn.joints)} joints, "
                 f"max |u| = {doc['max_displacement']:.6g} m ({int((~system.fixed).sum())} free coordinates)"])

    def _modal(self, spec, a, out, prog):
        from .analysis.constrained import SystemModalSettings, system_modal
        from .analysis.nonlinear import NewtonSettings
        from .post import vtk

        model, system, loaded = self.prepared
        spin = a.settings.get("spin")
        newton = NewtonSettings() if spin is None else NewtonSettings(n_steps=spin["n_steps"])
        eq = self._equilibrium(system, newton, prog) if loaded else None
        q, mu = (eq.q, eq.mu) if eq is not None else (system.q0, None)
        kw = {k: a.settings[k] for k in ("rigid_tol", "dense_limit") if k in self.given}
        if spin is not None:
            kw["coriolis"] = spin["coriolis"]
        res = system_modal(system, q, mu, SystemModalSettings(n_modes=a.settings["n_modes"],
                                                              load_factor=1.0 if loaded else 0.0, **kw))
        prog.step("modal solve")
        shapes = np.real(res.shapes)  # with the Coriolis coupling the shapes are complex: their real parts
        modes = []
        for k in range(len(res.omega2)):
            w = float(res.omega[k])
            stable = bool(np.isfinite(w))
            m = {"omega2": float(res.omega2[k]), "omega": w if stable else None,
                 "f": w / (2 * np.pi) if stable else None}
            if self.dyn.bodies:
                m["bodies"] = {}
                for i, b in enumerate(self.dyn.bodies):
                    du, theta = _body_increment(system, i, q, shapes[:, k])
                    m["bodies"][b["name"]] = {"translation": du.tolist(), "rotation": theta.tolist()}
            modes.append(m)
        state = {"about": "reference"}
        if eq is not None:
            state = {"about": "equilibrium", "load_factor": float(eq.load_factors[-1]),
                     "increments": len(eq.load_factors) - 1, "rigid_bodies": self._bodies(system, q),
                     "joint_reactions": self._reactions(system, a, q, mu)}
        doc = {**_header(spec, a, model), "system": self._system_info(system), "state": state,
               "rigid_modes": res.rigid_modes, "unstable_modes": res.unstable_modes, "dofs": res.dofs, "modes": modes,
               "note": "omega2 [rad^2/s^2] (< 0: unstable, omega and f null); shapes M-orthonormal: the bodies' "
                       "translation [m kg^-1/2] and small rotation [rad kg^-1/2]; vtu/xdmf: the plate's, scaled "
                       "to a largest nodal displacement of 1"}
        if spin is not None:
            doc["spin"] = {"rate": spin["rate"], "axis": list(spin["axis"]), "coriolis": spin["coriolis"]}
            doc["note"] += ("; seen in the frame turning at spin.rate about spin.axis through the origin, about the "
                            "centrifugal equilibrium with the spin softening of plate and bodies"
                            + ("; with the Coriolis coupling the shapes are complex: their real parts are written"
                               if spin["coriolis"] else ""))
        n = system.n_plate
        files = _write(out, a, doc, lambda: _csv([(i + 1, float(res.omega2[i]), float(res.omega[i]),
                                                   float(res.f[i])) for i in range(len(modes))],
                                                 ["mode", "omega2", "omega", "f"]),
                       lambda p, fmt: [vtk.write_modes(p, model, shapes[:n], fmt)])
        about = "the reference state" if eq is None else f"the equilibrium at load factor {state['load_factor']:.6g}"
        lines = [f"{a.name}: modes of {len(self.dyn.bodies)} rigid bodies, {len(self.dyn.joints)} joints and the "
                 f"plate ({spec.mesh.n_cells} {spec.mesh.cell_type}s) about {about}: {res.dofs} dofs, "
                 f"{res.rigid_modes} rigid modes, {res.unstable_modes} unstable"]
        lines += [f"  {i + 1:3d}  f = {m['f']:.6g} Hz  omega = {m['omega']:.6g} rad/s" if m["omega"] is not None
                  else f"  {i + 1:3d}  unstable: omega^2 = {m['omega2']:.6g} rad^2/s^2" for i, m in enumerate(modes)]
        return ({"name": a.name, "type": a.type, "files": files, "f": [m["f"] for m in modes],
                 "rigid_modes": res.rigid_modes}, lines)


def _multibody_block_errors(src, p, kind, block):
    """A non-dynamic block's settings that rigid bodies and joints do not take (raw values,
    checked before the tables; the schema checks the rest)."""
    solver = block.get("solver", "auto")
    if isinstance(solver, str) and solver not in CONSTRAINED_SOLVERS:
        raise src.error(f"{p}.solver", f"{solver!r} is not allowed with rigid bodies and joints (the constrained "
                        "saddle-point systems are factorized by scipy's SuperLU); allowed: "
                        + ", ".join(map(repr, CONSTRAINED_SOLVERS)))
    if kind == "nonlinear_static" and block.get("arc_length") is True:
        raise src.error(f"{p}.arc_length", "true is not allowed with rigid bodies and joints (arc length on a "
                        "constrained system is not yet supported by this version of flexplate; its equilibrium "
                        "is followed by load control: n_steps, stops); allowed: false")
    if kind == "modal":
        if block.get("kind") in ("transverse", "inplane"):
            raise src.error(f"{p}.kind", f"{block['kind']!r} is not allowed with rigid bodies and joints (modes "
                            "of a constrained system sorted by kind are not yet supported by this version of "
                            "flexplate); allowed: 'any' (or no kind)")
        if "shift" in block:
            raise src.error(f"{p}.shift", f"{_show(block['shift'])} is not allowed with rigid bodies and joints (the "
                            "constrained eigensolver shifts below zero by itself); allowed: no shift")


def _check_loads(src, model, load_terms) -> None:
    """Each [[load]] evaluates on the model and is finite: say which one before computing."""
    from .loads import evaluate_loads

    for path, term in load_terms:
        try:
            f, _ = evaluate_loads(model, [term], model.q0)
        except FlexplateError as exc:
            raise src.error(path, str(exc)) from None
        if not np.all(np.isfinite(f)):
            raise src.error(path, "the load is not finite")


def _check_output_packages(src, path: str, output) -> None:
    """VTU/XDMF output needs meshio (and h5py for XDMF): say so before computing."""
    if not set(output) & {"vtu", "xdmf"}:
        return
    from .meshio_io import require_meshio

    try:
        require_meshio()
        if "xdmf" in output:
            import h5py  # noqa: F401  (meshio's XDMF writer imports it)
    except ImportError:
        raise src.error(f"{path}.output", "XDMF output needs the optional package h5py: "
                        "pip install 'flexplate[mesh]'") from None
    except InputError as exc:
        raise src.error(f"{path}.output", str(exc)) from None


def dynamics_hook(doc: dict, src: Source, spec: ModelSpec):
    """The one hook for rigid bodies, joints and dynamic analyses.

    Called during validation (before anything is computed) when the document
    has ``[[rigid_body]]`` or ``[[joint]]`` tables or a ``type = "dynamic"``
    analysis block. It validates those tables (raising
    ``src.error(key_path, message)``) and returns a runner
    ``runner(spec, analysis: AnalysisSpec, out: Path, progress) -> dict``
    (the summary of one dynamic block, with a ``"files"`` list; or
    ``(summary, lines)``), which :func:`run` calls for every
    ``type = "dynamic"`` block; a runner with a ``check(spec, analysis)``
    method gets the model-level checks from :func:`build`.

    Rigid bodies and joints act in every dynamic, nonlinear_static, static
    and modal block of the file (a ``flexplate.multibody.Multibody``). For
    the non-dynamic blocks :func:`check_document` asks the runner's
    ``block(src, path, kind, settings, table)`` for their runner
    (:class:`MultibodyBlock`); a runner without ``block`` leaves them to the
    plate-only analyses. A buckling block next to bodies or joints is an
    error, as is a non-dynamic block whose sub-problem (the file's, default
    ``"transverse"``) is not ``"full"``, and the settings the constrained
    analyses do not take (:func:`_multibody_block_errors`), all before the
    tables are checked.
    """
    present = [k for k in MULTIBODY_TABLES if k in doc]
    if present:
        for i, a in enumerate(doc.get("analysis") or []):
            kind = a.get("type") if isinstance(a, dict) else None
            # an unknown or missing type is reported by the analysis schema
            if isinstance(kind, str) and kind in ANALYSIS_TYPES and kind not in MULTIBODY_ANALYSES:
                key = present[0]
                raise src.error(f"{key}[0]" if isinstance(doc[key], list) else key,
                                f"[[{key}]] tables are not yet supported by this version of flexplate in {kind} "
                                f"analyses (analysis[{i}]); rigid bodies and joints enter the "
                                f"{', '.join(MULTIBODY_ANALYSES)} analyses only: put the {kind} analysis in a "
                                "model file of its own")
            if isinstance(kind, str) and kind in MULTIBODY_ANALYSES and kind != "dynamic":
                # a non-dynamic block keeps the file's sub-problem (default "transverse"), a dynamic one "full"
                sub = a.get("subproblem", doc.get("subproblem", "transverse"))
                if sub in ("transverse", "inplane"):  # other values: the schema's error
                    key = present[0]
                    where = "its subproblem" if "subproblem" in a else (
                        "the file's subproblem" if "subproblem" in doc else "the default sub-problem")
                    raise src.error(f"{key}[0]" if isinstance(doc[key], list) else key,
                                    f"[[{key}]] tables are not yet supported by this version of flexplate in "
                                    f"{sub!r} {kind} analyses (analysis[{i}], {where}); rigid bodies and joints "
                                    "move the plate in 3-D: allowed: subproblem = 'full' (at the top of the file "
                                    "or in the block)")
                _multibody_block_errors(src, f"analysis[{i}]", kind, a)
    bodies = _rigid_bodies(doc, src)
    joints = _joints(doc, src, bodies)
    runner = DynamicRunner(bodies, joints)
    for i, a in enumerate(doc.get("analysis") or []):
        if isinstance(a, dict) and a.get("type") == "dynamic":
            runner.validate(doc, src, i, a)
    return runner


def check_document(doc: dict, src: Source, folder: Path | None = None) -> ModelSpec:
    """Validate a parsed document against the schema (no mesh is built yet)."""
    if not isinstance(doc, dict):
        raise src.error("", "the document is not a TOML table")
    top = _fields(src, "", {k: v for k, v in doc.items() if k not in TOP_TABLES}, TOP)
    if "geometry" not in doc:
        raise src.error("", "missing table [geometry]; allowed types: " + ", ".join(map(repr, GEOMETRY_TYPES)))
    g = _table(src, "geometry", doc["geometry"])
    gkind, gschema = _typed(src, "geometry", g, _geometry_schema(), GEOMETRY_TYPES, "geometry")
    geometry = {"type": gkind, **_fields(src, "geometry", g, gschema, also=("type",))}
    if "material" not in doc:
        raise src.error("", "missing table [material] (E, nu, rho)")
    material = _fields(src, "material", _table(src, "material", doc["material"]), MATERIAL)
    boundary = {}
    if "boundary" in doc:
        for k, v in _table(src, "boundary", doc["boundary"]).items():
            letters = EDGE_LETTERS if k in ("x0", "y0", "x1", "y1") else SET_LETTERS
            if isinstance(v, list):
                boundary[k] = Coordinates()(src, f"boundary.{k}", v)
            else:
                boundary[k] = Choice(*letters, upper=True)(src, f"boundary.{k}", v)
    loads = []
    raw_loads = doc.get("load", [])
    if not isinstance(raw_loads, list):
        raise src.error("load", "must be an array of tables [[load]]")
    for i, ld in enumerate(raw_loads):
        p = f"load[{i}]"
        ld = _table(src, p, ld, "[load]")
        kind, schema = _typed(src, p, ld, LOADS, LOAD_TYPES, "load")
        loads.append({"type": kind, "path": p, **_fields(src, p, ld, schema, also=("type",))})
    raw = doc.get("analysis")
    if raw is None:
        raise src.error("", "missing [[analysis]]; allowed types: " + ", ".join(map(repr, ANALYSIS_TYPES)))
    if not isinstance(raw, list) or not raw:
        raise src.error("analysis", "must be an array of tables [[analysis]] (at least one)")
    spec = ModelSpec(src, folder or Path("."), top["title"], top["element"], top["thickness"], top["subproblem"],
                     geometry, material, boundary, loads, [], drilling=top["drilling"])
    runner = None
    multibody = any(k in doc for k in MULTIBODY_TABLES)
    if multibody or any(isinstance(a, dict) and a.get("type") == "dynamic" for a in raw):
        runner = dynamics_hook(doc, src, spec)
    # the non-dynamic blocks of a file with rigid bodies and joints: the runner's (DynamicRunner.block)
    blocks = getattr(runner, "block", None) if multibody else None
    multibody = blocks is not None
    counts = {}
    for a in raw:
        if isinstance(a, dict) and isinstance(a.get("type"), str):
            counts[a["type"]] = counts.get(a["type"], 0) + 1
    names = set()
    for i, a in enumerate(raw):
        p = f"analysis[{i}]"
        a = _table(src, p, a, "[analysis]")
        kind, schema = _typed(src, p, a, ANALYSES, ANALYSIS_TYPES, "analysis")
        if kind == "dynamic":
            settings = {k: v for k, v in a.items() if k not in ANALYSIS_COMMON and k != "type"}
            common = _fields(src, p, {k: v for k, v in a.items() if k in ANALYSIS_COMMON}, ANALYSIS_COMMON)
        else:
            if multibody:
                schema = {**schema, **MULTIBODY_BLOCK}
            vals = _fields(src, p, a, {**ANALYSIS_COMMON, **schema}, also=("type",))
            common = {k: vals.pop(k) for k in ANALYSIS_COMMON}
            settings = vals
        name = common["name"] or (kind if counts.get(kind, 0) == 1 else f"{kind}{i + 1}")
        if name in names:
            raise src.error(f"{p}.name", f"{name!r} is used by an earlier analysis; names must be unique")
        clash = _name_clash(name, kind, names)
        if clash:
            raise src.error(f"{p}.name", clash)
        names.add(name)
        # a dynamic block moves in 3-D: the sub-problem "full" unless the block or the file names one
        sub = common["subproblem"] or (top["subproblem"] if kind != "dynamic" or "subproblem" in doc else "full")
        block_runner = runner if kind == "dynamic" else None
        if multibody and kind != "dynamic":
            block_runner = blocks(src, p, kind, settings, a)
        spec.analyses.append(AnalysisSpec(i, p, kind, name, sub, common["output"], settings, block_runner))
    return spec


#: files of the output folder that belong to the run, not to an analysis block
RESERVED_FILES = ("summary.json", ".flexplate-manifest.json", ".flexplate.lock")


def block_files(name: str, kind: str, output=("json", "csv", "vtu", "xdmf")) -> list[str]:
    """The files an analysis block named ``name`` writes (its series steps aside:
    ``series_pattern``)."""
    files = [f"{name}.{fmt}" for fmt in output]
    if kind in ("dynamic", "nonlinear_static") and "vtu" in output:
        files.append(f"{name}.pvd")
    if kind == "dynamic":
        files += [f"{name}.ckpt", f"{name}.ckpt.json"]
    return files


def series_pattern(name: str) -> str:
    """Glob of a block's per-step ``.vtu`` files."""
    return f"{name}_[0-9][0-9][0-9][0-9].vtu"


def _name_clash(name: str, kind: str, earlier) -> str | None:
    """Why the block name ``name`` would write over another block's (or the run's) files, or None."""
    import fnmatch

    mine = set(block_files(name, kind)) | {f"{name}.pvd", f"{name}.ckpt", f"{name}.ckpt.json"}
    for f in RESERVED_FILES:
        if f in mine:
            return f"{name!r} is not allowed: its output {f} is the run's own file; choose another name"
    for other in earlier:
        theirs = set(block_files(other, "dynamic"))
        if mine & theirs or any(fnmatch.fnmatch(f, series_pattern(other)) for f in mine) \
                or any(fnmatch.fnmatch(f, series_pattern(name)) for f in theirs):
            return (f"{name!r} is not allowed: its files would collide with those of the analysis {other!r} "
                    f"({other}_0001.vtu, {other}.ckpt.json, ...); choose another name")
    return None


#: the largest model file read [bytes]; a model is a few kB, its meshes live in their own files
MAX_MODEL_BYTES = 16 << 20


def parse(path) -> tuple[dict, Source]:
    """Read and parse a model file: (document, source). Only a regular file of at most
    ``MAX_MODEL_BYTES`` is read (a device such as /dev/zero would be read forever, a FIFO
    would hang); a UTF-8 byte-order mark is skipped."""
    import stat

    path = Path(path)
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise ModelFileError(f"{path}: model file does not exist") from None
    except OSError as exc:
        raise ModelFileError(f"{path}: model file cannot be read ({exc.strerror})") from None
    if stat.S_ISDIR(mode):
        raise ModelFileError(f"{path}: is a folder; allowed: a TOML model file")
    if not stat.S_ISREG(mode):
        raise ModelFileError(f"{path}: is not a regular file (a device, FIFO or socket); allowed: a TOML model file")
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_MODEL_BYTES + 1)
        if len(data) > MAX_MODEL_BYTES:
            raise ModelFileError(f"{path}: model file larger than {MAX_MODEL_BYTES >> 20} MB; allowed: a TOML model "
                                 "file (meshes belong in their own files)")
        text = data.decode("utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelFileError(f"{path}: model file cannot be read ({type(exc).__name__}: {exc})") from None
    return parse_text(text, str(path))


def parse_text(text: str, name: str = "<model>") -> tuple[dict, Source]:
    text = text.removeprefix("\ufeff")
    try:
        doc = tomllib.loads(text)
    except RecursionError:
        raise ModelFileError(f"{name}: arrays or tables nested too deeply; allowed: a model file's few levels") \
            from None
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        where = f"{name}:{m.group(1)}" if m else name
        msg = re.sub(r"\s*\(at line \d+, column \d+\)", "", msg) + (f" (column {m.group(2)})" if m else "")
        raise ModelFileError(f"{where}: malformed TOML: {msg}") from None
    return doc, Source(name, text, key_lines(text))


# -- building (still before any computation) ------------------------------------------------
def _mesh(spec: ModelSpec):
    from . import meshgen
    from .errors import MeshError
    from .limits import check_mesh_size
    from .mesh import rectangle_quads

    src, g = spec.source, spec.geometry
    kind = g["type"]
    try:
        if kind == "rectangle":
            nx = g["nx"]
            ny = g["ny"] or nx
            try:
                check_mesh_size((nx + 1) * (ny + 1), 2 * nx * ny, f"nx * ny = {nx * ny} cells")
            except InputError as exc:
                raise src.error("geometry.nx", str(exc)) from None
            cell = "triangle"
            if spec.element:
                from .elements.base import element_class

                cell = element_class(spec.element).cell_type
            if cell == "quad":
                if g["pattern"] is not None:
                    raise src.error("geometry.pattern", f"element {spec.element!r} uses quadrilaterals; a triangle "
                                    "pattern is not allowed here")
                return rectangle_quads(nx, ny, g["a"], g["b"])
            from .mesh import DEFAULT_PATTERN

            return meshgen.structured_triangles(nx, ny, g["a"], g["b"], g["pattern"] or DEFAULT_PATTERN)
        if kind == "mesh":
            from .meshio_io import read_mesh

            f = Path(g["file"])
            f = f if f.is_absolute() else spec.folder / f
            try:
                mesh = read_mesh(f, g["format"])
            except FlexplateError as exc:
                raise src.error("geometry.file", str(exc)) from None
            return mesh
        ext = {"circle": 2 * g.get("radius", 1.0), "annulus": 2 * g.get("radius", 1.0), "lshape": g.get("a", 1.0)}[kind]
        n_est = 2.0 * (ext / g["size"]) ** 2  # triangles of a mesh of element size ``size``
        try:
            check_mesh_size(min(n_est, 1e30), min(2 * n_est, 1e30), f"size = {g['size']!r} on a plate of extent {ext:g}")
        except InputError as exc:
            raise src.error("geometry.size", str(exc)) from None
        from .meshio_io import gmsh_available, gmsh_mesh

        if kind == "circle":
            use_gmsh = g["generator"] == "gmsh" or (g["generator"] == "auto" and gmsh_available())
            if not use_gmsh:
                n = max(1, int(round(g["radius"] / g["size"])))
                return meshgen.disk(n, g["radius"], jitter=0.1, seed=0)
            if not gmsh_available():
                raise src.error("geometry.generator", "'gmsh' needs the optional package gmsh: "
                                "pip install 'flexplate[gmsh]' (or generator = 'meshgen')")
            return gmsh_mesh("circle", g["size"], radius=g["radius"])
        if not gmsh_available():
            raise src.error("geometry.type", f"{kind!r} meshes are generated with the optional package gmsh: "
                            "pip install 'flexplate[gmsh]'")
        if kind == "annulus":
            if g["inner_radius"] >= g["radius"]:
                raise src.error("geometry.inner_radius", f"{g['inner_radius']!r} is not allowed; allowed: "
                                f"0 < inner_radius < radius = {g['radius']!r}")
            return gmsh_mesh("annulus", g["size"], radius=g["radius"], inner_radius=g["inner_radius"])
        return gmsh_mesh("lshape", g["size"], a=g["a"])
    except ModelFileError:
        raise
    except (FlexplateError, MeshError) as exc:
        raise src.error("geometry", str(exc)) from None


def _ordered_edge(mesh, nodes, src, path):
    """A node set sorted along its straight line (an edge load needs the order)."""
    P = mesh.nodes[nodes]
    if len(nodes) < 2:
        raise src.error(path, f"the edge has {len(nodes)} node(s); an edge load needs at least 2")
    c = P.mean(axis=0)
    _, s, vt = np.linalg.svd(P - c, full_matrices=False)
    size = max(mesh.size)
    if np.max(np.abs((P - c) @ vt[1])) > 1e-9 * size:
        raise src.error(path, "the node set is not a straight line; an edge load needs a straight edge")
    return nodes[np.argsort((P - c) @ vt[0])]


def _load_terms(spec: ModelSpec):
    from . import loads as L

    src, mesh = spec.source, spec.mesh
    out = []

    def nodes_of(ref, path):
        if isinstance(ref, str):
            if ref not in mesh.node_sets:
                raise src.error(path, f"unknown node set {ref!r}; this mesh has {sorted(mesh.node_sets)}")
            return ref
        bad = [i for i in ref if i >= mesh.n_nodes]
        if bad:
            raise src.error(path, f"node {bad[0]} does not exist; allowed: 0..{mesh.n_nodes - 1}")
        return np.array(ref, dtype=np.int64)

    for ld in spec.loads:
        p, t = ld["path"], ld["type"]
        if t == "edge":
            if ld["edge"] not in mesh.node_sets:
                raise src.error(f"{p}.edge", f"unknown node set {ld['edge']!r}; this mesh has {sorted(mesh.node_sets)}")
            nodes = _ordered_edge(mesh, mesh.node_set(ld["edge"]), src, f"{p}.edge")
            out.append((p, _EdgeLoadOnNodes(nodes, ld["force"], ld["moment"])))
        elif t == "nodal_force":
            out.append((p, L.NodalForce(nodes_of(ld["nodes"], f"{p}.nodes"), ld["force"])))
        elif t == "nodal_moment":
            out.append((p, L.NodalMoment(nodes_of(ld["nodes"], f"{p}.nodes"), ld["moment"], ld["follower"])))
        elif t == "gravity":
            out.append((p, L.Gravity(ld["g"])))
        elif t == "pressure":
            out.append((p, L.Pressure(ld["p"])))
        elif t == "edge_moment":
            if ld["edge"] not in mesh.node_sets:
                raise src.error(f"{p}.edge", f"unknown node set {ld['edge']!r}; this mesh has {sorted(mesh.node_sets)}")
            nodes = _ordered_edge(mesh, mesh.node_set(ld["edge"]), src, f"{p}.edge")
            P = mesh.nodes[nodes]
            if np.ptp(P[:, 0]) > 1e-9 * max(mesh.size):
                raise src.error(f"{p}.edge", "an edge_moment bends the plate in the x-z plane: it needs an edge "
                                "along y (x = const), e.g. x1")
            seg = np.abs(np.diff(P[:, 1]))
            w = np.zeros(len(nodes))
            w[:-1] += seg / 2
            w[1:] += seg / 2
            out.append((p, _EdgeMoment(nodes, ld["moment"] * w)))
        else:
            out.append((p, L.SlopeMoment(nodes_of(ld["nodes"], f"{p}.nodes"), ld["moment"])))
    return out


@dataclass(frozen=True, eq=False)
class _EdgeMoment:
    """A moment per length about -y on an edge along y, lumped to its nodes (``moments``: N m per node),
    as ``examples.statics`` applies end moments: ``NodalMoment`` (dead, global) on elements with rotation
    coordinates, ``SlopeMoment`` (conservative in x-z bending) on the ANCF ones."""

    nodes: np.ndarray
    moments: np.ndarray

    def evaluate(self, model, q):
        from .loads import NodalMoment, SlopeMoment

        if getattr(model.kernel, "rotation_dofs", None) is not None:
            m = np.zeros((len(self.nodes), 3))
            m[:, 1] = -self.moments
            return NodalMoment(self.nodes, m).evaluate(model, q)
        return SlopeMoment(self.nodes, self.moments).evaluate(model, q)


@dataclass(frozen=True)
class _EdgeLoadOnNodes:
    """``loads.EdgeLoad`` on an explicit, ordered node list (node sets of mesh files are unordered)."""

    nodes: np.ndarray
    force: tuple
    moment: tuple

    def evaluate(self, model, q):
        return model.kernel.edge_load(self.nodes, self.force, self.moment), None


def build(spec: ModelSpec) -> ModelSpec:
    """Mesh, section, models and loads, with every check that needs them."""
    from .analysis.static import unrestrained_parts
    from .elements.base import default_triangle
    from .loads import evaluate_loads
    from .material import Material, Section

    src = spec.source
    spec.mesh = _mesh(spec)
    mesh = spec.mesh
    if spec.element is None:
        spec.element_name = default_triangle(mesh) if mesh.cell_type == "triangle" else "ancf-tp"
    else:
        spec.element_name = spec.element
    try:
        spec.section = Section(Material(**spec.material), spec.thickness)
    except InputError as exc:
        raise src.error("material", str(exc)) from None
    from .elements.base import element_class

    dof_names = element_class(spec.element_name).dof_names
    if spec.drilling is not None and "drilling" not in element_class(spec.element_name).options:
        raise src.error("drilling", f"element {spec.element_name!r} has no drilling rotation; drilling applies to "
                        "the triangles (dkt-spacar, dkt-batoz)")
    for name, v in spec.boundary.items():
        if name not in mesh.node_sets:
            raise src.error(f"boundary.{name}", f"unknown edge or node set {name!r}; this mesh has "
                            f"{', '.join(sorted(mesh.node_sets))}")
        if not isinstance(v, str):
            for i, c in enumerate(v):
                if c not in dof_names:
                    raise src.error(f"boundary.{name}[{i}]", f"{c!r} is not a coordinate of element "
                                    f"{spec.element_name!r}; allowed: {', '.join(dof_names)}")
    spec.load_terms = _load_terms(spec)
    for a in spec.analyses:
        if a.type == "dynamic" or a.runner is not None:
            check = getattr(a.runner, "check", None)
            if check is not None:
                check(spec, a)
            continue
        where = "element" if spec.element else "geometry"
        try:
            model = spec.model(a.subproblem)
        except FlexplateError as exc:
            raise src.error(where if " needs a " in str(exc) else "boundary", str(exc)) from None
        try:
            model.kernel  # noqa: B018  (element data: ANCF checks for parallelogram cells here)
            model.fixed_mask  # noqa: B018
        except FlexplateError as exc:
            raise src.error(where, str(exc)) from None
        if a.settings.get("solver"):
            from .solvers import resolve

            try:
                resolve(a.settings["solver"])
            except InputError as exc:
                raise src.error(f"{a.path}.solver", str(exc)) from None
        _check_output_packages(src, a.path, a.output)
        if a.type in ("static", "nonlinear_static", "buckling"):
            if not spec.load_terms:
                raise src.error(f"{a.path}.type", f"a {a.type} analysis needs loads; add [[load]] tables")
            bad = unrestrained_parts(model)
            if bad:
                parts = "; ".join(f"{label}: {', '.join(names)} free" for label, names in bad)
                raise src.error(f"{a.path}.type", f"the {a.type} problem is not restrained: {parts} "
                                f"(boundary conditions {model.bc!r}, sub-problem {model.subproblem!r}); "
                                "fix more edges in [boundary]")
            _check_loads(src, model, spec.load_terms)
            f, _ = evaluate_loads(model, [t for _, t in spec.load_terms], model.q0)
            if not np.any(model.reduce(f)):
                raise src.error(f"{a.path}.type", f"the loads do nothing on the free coordinates of the "
                                f"{a.subproblem!r} sub-problem")
        spin = a.settings.get("spin") if a.type == "modal" else None
        if spin is not None:
            if a.subproblem != "full":
                raise src.error(f"{a.path}.spin", f"a spinning plate moves in 3-D: the {a.subproblem!r} sub-problem "
                                "is not allowed with spin; allowed: subproblem = 'full'")
            if spin["coriolis"] and (a.settings["kind"] not in (None, "any") or a.settings["shift"] is not None
                                     or a.settings["solver"] not in ("auto", "scipy")):
                raise src.error(f"{a.path}.spin", "the modes with the Coriolis coupling are complex: kind, shift and "
                                "solver are not available with them; allowed: coriolis = false for those keys")
        if a.type == "modal" and a.settings["kind"] not in (None, "any"):
            if a.subproblem != "full" and a.settings["kind"] != a.subproblem:
                raise src.error(f"{a.path}.kind", f"{a.settings['kind']!r} modes do not exist in the "
                                f"{a.subproblem!r} sub-problem; allowed: {a.subproblem!r} or 'any'")
    return spec


def load(path) -> ModelSpec:
    """Parse, validate and build a model file; nothing is computed yet."""
    doc, src = parse(path)
    return build(check_document(doc, src, Path(path).resolve().parent))


def load_text(text: str, name: str = "<model>", folder=None) -> ModelSpec:
    doc, src = parse_text(text, name)
    return build(check_document(doc, src, Path(folder or ".")))


# -- running -------------------------------------------------------------------------------
def _mesh_info(spec):
    m = spec.mesh
    return {"nodes": m.n_nodes, "cells": m.n_cells, "cell_type": m.cell_type, "pattern": m.pattern,
            "source": spec.geometry.get("file") or spec.geometry["type"]}


def _header(spec, a, model):
    return {"type": a.type, "name": a.name, "title": spec.title, "element": model.element.name,
            "subproblem": a.subproblem, "bc": model.bc, "node_set_bcs": dict(model.node_set_bcs),
            "mesh": _mesh_info(spec), "thickness": spec.thickness, "material": dict(spec.material),
            "free_dofs": int(model.n_free)}


def _csv(rows, header) -> str:
    lines = [",".join(header)]
    for r in rows:
        lines.append(",".join(f"{v:.12g}" if isinstance(v, float) else str(v) for v in r))
    return "\n".join(lines) + "\n"


def _run_modal(spec, a, model, out, prog):
    from .analysis.modal import ModalSettings, modal
    from .post import vtk

    s = dict(a.settings)
    kind = s.pop("kind")
    spin = s.pop("spin", None)
    if kind is None:
        kind = {"transverse": "transverse", "inplane": "inplane"}.get(a.subproblem)
    kind = None if kind == "any" else kind
    if spin is not None:
        return _run_spinning_modal(spec, a, model, out, prog, spin, kind, s)
    res = modal(model, ModalSettings(kind=kind, **s))
    prog.step("modal solve")
    modes = [{"Omega": float(O), "omega": float(o), "f": float(f), "kind": k}
             for O, o, f, k in zip(res.Omega, res.omega, res.f, res.kind)]
    doc = {**_header(spec, a, model), "rigid_modes": res.rigid_modes, "modes": modes}
    files = _write(out, a, doc, lambda: _csv([(i + 1, m["omega"], m["f"], m["Omega"], m["kind"])
                                             for i, m in enumerate(modes)], ["mode", "omega", "f", "Omega", "kind"]),
                   lambda p, fmt: [vtk.write_modes(p, model, res.shapes, fmt)])
    lines = [f"{a.name}: {model.element.name}, {spec.mesh.n_cells} {spec.mesh.cell_type}s, {model.n_free} free dofs, "
             f"{res.rigid_modes} rigid modes"]
    lines += [f"  {i + 1:3d}  f = {m['f']:.6g} Hz  omega = {m['omega']:.6g} rad/s  {m['kind']}"
              for i, m in enumerate(modes)]
    return {"name": a.name, "type": a.type, "files": files, "f": [m["f"] for m in modes]}, lines


def _run_spinning_modal(spec, a, model, out, prog, spin, kind, s):
    """A modal block with ``spin``: the centrifugal equilibrium, then the modes about it."""
    from .analysis.spinning import spinning_modes
    from .post import vtk

    W, axis = spin["rate"], np.asarray(spin["axis"], float)
    opts = {k: v for k, v in s.items() if k != "n_modes"}
    try:
        res = spinning_modes(model, W, axis, n_modes=s["n_modes"], coriolis=spin["coriolis"], n_steps=spin["n_steps"],
                             kind=kind, modal_settings={k: v for k, v in opts.items() if k != "dense_limit"}
                             if not spin["coriolis"] else None, dense_limit=s["dense_limit"],
                             progress=prog.step)
    except InputError as exc:
        raise spec.source.error(f"{a.path}.spin", str(exc)) from None
    omega, growth, shapes, kinds = res.omega, res.growth, np.real(res.shapes), res.kind
    umax = float(np.linalg.norm(vtk.displacements(model, res.q), axis=1).max())
    modes = [{"omega": float(o), "f": float(o / (2 * np.pi)), "growth": float(g), "kind": k}
             for o, g, k in zip(omega, growth, kinds)]
    doc = {**_header(spec, a, model), "spin": {"rate": W, "axis": axis.tolist(), "centre": res.centre.tolist(),
                                               "coriolis": spin["coriolis"], "max_displacement": umax,
                                               "stretch": res.stretch},
           "rigid_modes": int(res.rigid_modes), "modes": modes,
           "note": "seen in the frame turning with the plate, about its centrifugally stretched equilibrium with "
                   "the spin softening" + ("; with the Coriolis coupling the shapes are complex: their real parts "
                                           "are written" if spin["coriolis"] else "")}
    files = _write(out, a, doc, lambda: _csv([(i + 1, m["omega"], m["f"], m["growth"], m["kind"])
                                             for i, m in enumerate(modes)], ["mode", "omega", "f", "growth", "kind"]),
                   lambda p, fmt: [vtk.write_modes(p, model, shapes, fmt)])
    lines = [f"{a.name}: spinning at {W:.6g} rad/s ({'with' if spin['coriolis'] else 'without'} Coriolis), "
             f"{model.n_free} free dofs, {res.rigid_modes} rigid modes"]
    lines += [f"  {i + 1:3d}  f = {m['f']:.6g} Hz  omega = {m['omega']:.6g} rad/s  {m['kind']}"
              for i, m in enumerate(modes)]
    return {"name": a.name, "type": a.type, "files": files, "f": [m["f"] for m in modes]}, lines


def _run_static(spec, a, model, out, prog):
    from .analysis.static import linear_static
    from .loads import evaluate_loads
    from .post import vtk

    f, _ = evaluate_loads(model, [t for _, t in spec.load_terms], model.q0)
    u = linear_static(model, f, a.settings["solver"])
    prog.step("linear solve")
    d = vtk.increment_displacements(model, u)
    P = spec.mesh.points
    doc = {**_header(spec, a, model), "max_displacement": float(np.linalg.norm(d, axis=1).max()),
           "displacement": d}
    files = _write(out, a, doc,
                   lambda: _csv([(i, *map(float, P[i]), *map(float, d[i])) for i in range(len(P))],
                                ["node", "x", "y", "z", "ux", "uy", "uz"]),
                   lambda p, fmt: [vtk.write_point_data(p, spec.mesh, {"displacement": d}, fmt)])
    return ({"name": a.name, "type": a.type, "files": files, "max_displacement": doc["max_displacement"]},
            [f"{a.name}: linear static, max |u| = {doc['max_displacement']:.6g} m ({model.n_free} free dofs)"])


def _run_nonlinear(spec, a, model, out, prog):
    from .analysis.nonlinear import ConvergenceError, NewtonSettings, solve_static
    from .post import vtk

    kernel = model.kernel
    state = kernel.state()  # the DKT's nodal frames: the model's reference for the blocks after this one
    failure = None
    try:
        path = solve_static(model, [t for _, t in spec.load_terms], NewtonSettings(**a.settings),
                            progress=lambda lam: prog.step(f"load factor {lam:.4g}"))
    except ConvergenceError as exc:
        if exc.partial is None:
            raise
        failure, path = str(exc), exc.partial  # write the converged increments, then report
    finally:
        kernel.set_state(state)
    lam = [float(v) for v in path.load_factors]
    umax = [float(np.linalg.norm(vtk.displacements(model, q), axis=1).max()) for q in path.states]
    iters = [len(h) for h in path.residuals]
    final = vtk.displacements(model, path.q)
    doc = {**_header(spec, a, model), "load_factors": lam, "max_displacement": umax, "iterations": iters,
           "final_displacement": final, "status": "failed" if failure else "completed"}
    if failure:
        doc["error"] = failure
    files = _write(out, a, doc,
                   lambda: _csv([(k, lam[k], umax[k], iters[k]) for k in range(len(lam))],
                                ["step", "load_factor", "max_displacement", "iterations"]),
                   lambda p, fmt: vtk.write_series(p.parent, a.name, model, path.states, lam, fmt))
    summary = {"name": a.name, "type": a.type, "files": files, "load_factors": lam}
    if failure:
        raise AnalysisFailure(f"{failure}; the {len(lam) - 1} converged increments are written", summary)
    return (summary, [f"{a.name}: nonlinear static, {len(lam) - 1} increments to load factor {lam[-1]:.6g}, "
                      f"max |u| = {umax[-1]:.6g} m"])


def _run_buckling(spec, a, model, out, prog):
    from .analysis.buckling import linear_buckling
    from .post import vtk

    res = linear_buckling(model, [t for _, t in spec.load_terms], a.settings["n_modes"], a.settings["solver"])
    prog.step("buckling eigenproblem")
    modes = [{"load_factor": float(v)} for v in res.load_factors]
    doc = {**_header(spec, a, model), "modes": modes, "buckles": res.buckles, "verdict": res.message,
           "reversed_load_factors": [float(v) for v in res.reversed_factors]}
    files = _write(out, a, doc, lambda: _csv([(i + 1, m["load_factor"]) for i, m in enumerate(modes)],
                                             ["mode", "load_factor"]),
                   (lambda p, fmt: [vtk.write_modes(p, model, res.shapes, fmt)]) if res.buckles else None)
    lines = [f"{a.name}: linear buckling, {res.message}"] + [f"  {i + 1:3d}  load factor {m['load_factor']:.6g}"
                                                           for i, m in enumerate(modes)]
    return {"name": a.name, "type": a.type, "files": files, "load_factors": [m["load_factor"] for m in modes]}, lines


def _write(out: Path, a, doc, csv_text, mesh_writer) -> list[str]:
    from .io import write_json, write_text

    files = []
    for fmt in a.output:
        p = out / f"{a.name}.{fmt}"
        if fmt == "json":
            files.append(write_json(p, doc))
        elif fmt == "csv":
            files.append(write_text(p, csv_text()))
        elif mesh_writer is not None:  # None: nothing to show on the mesh (no buckling mode)
            files += mesh_writer(p, fmt)
    return [str(Path(f).relative_to(out)) for f in files]


RUNNERS = {"modal": _run_modal, "static": _run_static, "nonlinear_static": _run_nonlinear,
           "buckling": _run_buckling}


def run(spec: ModelSpec, out, quiet: bool = False, echo=print, resume: bool = False) -> dict:
    """Run every analysis block of a built model; write the outputs under ``out``.

    ``resume``: dynamic blocks continue from their checkpoints ``out/<name>.ckpt``.
    Returns the summary (also written as ``summary.json``). The folder is locked for the
    run, and every file it will write is checked first: a file of the same name that
    flexplate did not write stops the run before it computes (``flexplate.outdir``).
    A failing analysis leaves what converged, and ``summary.json`` says which failed.
    """
    from .outdir import OutputFolder

    if str(out) == "":
        raise InputError("--out '' is not allowed; allowed: a folder (created if missing)")
    with OutputFolder(out) as folder:
        folder.claim(RESERVED_FILES[:1] + tuple(f for a in spec.analyses for f in block_files(a.name, a.type, a.output)))
        for a in spec.analyses:
            folder.claim_pattern(series_pattern(a.name))
        return _run_blocks(spec, folder, quiet, echo, resume)


def _run_blocks(spec: ModelSpec, folder, quiet, echo, resume) -> dict:
    from .io import write_json
    from .progress import Progress

    out = folder.path
    spec.resume = resume
    results = []
    t0 = time.perf_counter()

    def finish(status, error=None):
        summary = {"model": spec.source.name, "title": spec.title, "element": spec.element_name,
                   "mesh": _mesh_info(spec), "analyses": results, "status": status,
                   "seconds": round(time.perf_counter() - t0, 3)}
        if error:
            summary["error"] = error
        write_json(out / "summary.json", summary)
        folder.record(["summary.json"])
        return summary

    for a in spec.analyses:
        prog = Progress(0, quiet, label=a.name, delay=1.0)
        started = time.time() - 1.0  # file times may be truncated to the second
        try:
            if a.type == "dynamic" or a.runner is not None:
                r = a.runner(spec, a, out, prog)
                summary, lines = r if isinstance(r, tuple) else (r, [])
            else:
                summary, lines = RUNNERS[a.type](spec, a, spec.model(a.subproblem), out, prog)
        except AnalysisFailure as exc:
            # the analysis diverged or did not converge: what converged is written (exc.partial names
            # the files), summary.json says which analysis failed and why, the run exits 1
            partial = exc.partial if isinstance(exc.partial, dict) else {}
            _record_block(folder, a, partial.get("files", []))
            results.append({"name": a.name, "type": a.type, "files": [], **partial, "status": "failed",
                            "error": str(exc)})
            err = spec.source.failure(f"{a.path}.type", f"the {a.type} analysis {a.name!r} failed: {exc}")
            finish("failed", str(err))
            raise err from None
        except (RuntimeError, ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
            if isinstance(exc, FlexplateError):
                raise
            # a singular factorization (a mechanism the rigid-motion check cannot see), no eigen-convergence,
            # non-finite matrices (LAPACK refuses them with a ValueError: e.g. a denormal thickness)
            err = spec.source.error(f"{a.path}.type", f"the {a.type} analysis {a.name!r} failed: "
                                    f"{type(exc).__name__}: {' '.join(str(exc).split())}")
            results.append({"name": a.name, "type": a.type, "files": [], "status": "failed", "error": str(err)})
            finish("failed", str(err))
            raise err from None
        finally:
            prog.close()
            # an interrupted block (Ctrl-C) may have written its checkpoint or files: flexplate's
            folder.adopt_new(block_files(a.name, a.type, a.output) + [series_pattern(a.name)], started)
        _record_block(folder, a, summary.get("files", []))
        results.append({**summary, "status": "completed"})
        for line in lines:
            echo(line)
    return finish("completed")


def _record_block(folder, a, files) -> None:
    """Note the block's files as flexplate's; drop the steps of an earlier, longer series."""
    folder.record(files)
    folder.remove_stale(series_pattern(a.name), files)


def run_file(path, out=None, quiet: bool = False, echo=print, resume: bool = False) -> dict:
    """``flexplate run``: load (validating everything), then run; outputs in ``out``
    (default ``./<model name>-results``); ``resume``: ``flexplate run --resume``."""
    spec = load(path)
    out = Path(out) if out is not None else Path.cwd() / f"{Path(path).stem}-results"
    return run(spec, out, quiet, echo, resume)
