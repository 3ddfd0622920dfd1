"""TOML model files: validate, build and run (``flexplate run model.toml``).

The format is described in ``docs/model-format.md``. In short::

    title = "clamped circular plate"
    element = "dkt-batoz"          # optional: default_triangle(mesh) / "ancf-tp" on quads
    thickness = 0.01
    subproblem = "transverse"      # transverse | inplane | full
    drilling = 0.01                # optional, DKT only: drilling stiffness factor (0 fixes rz)
    bending_strain = "unit-edge"   # optional, DKT only: "eq2" (default, the paper's) | "unit-edge"
    membrane = "andes"             # optional, DKT only: "cst" (default, the paper's) | "andes" (OPT)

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
:func:`dynamics_hook` (:mod:`.document`). With bodies and joints, ``nonlinear_static``,
``static`` and ``modal`` blocks run on the same ``Multibody``
(``analysis.constrained``: ``equilibrium``, ``system_modal``; :class:`MultibodyBlock`).

The package's modules follow the path of a file through flexplate:
:mod:`.source` (text, key lines, errors) -> :mod:`.schema` and :mod:`.bodies`
(what may be written) -> :mod:`.document` (validation) -> :mod:`.build` (mesh,
loads, model; :mod:`.checks`) -> :mod:`.runners` (one module per kind of block)
-> :mod:`.output` and :mod:`.run` (the owned output folder).
"""

from .bodies import body_motion, prescribed_motion
from .build import build, load, load_text
from .document import check_document, dynamics_hook
from .output import RESERVED_FILES, block_files, series_pattern
from .run import RUNNERS, run, run_file
from .runners.dynamic import DynamicRunner
from .runners.multibody import MultibodyBlock
from .schema import ANALYSIS_TYPES, GEOMETRY_TYPES, JOINT_TYPES, LOAD_TYPES, OUTPUT_FORMATS, AnalysisSpec, ModelSpec
from .source import ModelFileError, Source, key_lines, line_of, parse, parse_text

__all__ = [
    "ANALYSIS_TYPES", "GEOMETRY_TYPES", "JOINT_TYPES", "LOAD_TYPES", "OUTPUT_FORMATS", "RESERVED_FILES", "RUNNERS",
    "AnalysisSpec", "DynamicRunner", "ModelFileError", "ModelSpec", "MultibodyBlock", "Source", "prescribed_motion",
    "block_files", "body_motion", "build", "check_document", "dynamics_hook", "key_lines", "line_of", "load",
    "load_text", "parse", "parse_text", "run", "run_file", "series_pattern",
]
