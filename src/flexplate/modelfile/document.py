"""Validation of a parsed document against the schema (no mesh is built yet)."""

from __future__ import annotations

from pathlib import Path

from .bodies import _joints, _rigid_bodies
from .output import _name_clash
from .runners import HookRunner
from .runners.dynamic import DynamicRunner
from .runners.multibody import MULTIBODY_BLOCK, _multibody_block_errors
from .schema import (
    ANALYSES,
    ANALYSIS_COMMON,
    ANALYSIS_TYPES,
    EDGE_LETTERS,
    GEOMETRY_TYPES,
    LOAD_TYPES,
    LOADS,
    MATERIAL,
    MULTIBODY_ANALYSES,
    MULTIBODY_TABLES,
    SET_LETTERS,
    TOP,
    TOP_TABLES,
    AnalysisSpec,
    Choice,
    Coordinates,
    ModelSpec,
    _fields,
    _geometry_schema,
    _table,
    _typed,
)
from .source import Source


def dynamics_hook(doc: dict, src: Source, spec: ModelSpec) -> HookRunner:
    """The one hook for rigid bodies, joints and dynamic analyses.

    Called during validation (before anything is computed) when the document
    has ``[[rigid_body]]`` or ``[[joint]]`` tables or a ``type = "dynamic"``
    analysis block. It validates those tables (raising
    ``src.error(key_path, message)``) and returns the :class:`~.runners.dynamic.DynamicRunner`
    (a :class:`~.runners.BlockRunner`): :func:`build` calls its ``check(spec, analysis)``
    (the model-level checks) and :func:`run` calls it,
    ``runner(spec, analysis: AnalysisSpec, out: Path, progress) -> dict`` (the summary of
    one dynamic block, with a ``"files"`` list; or ``(summary, lines)``), for every
    ``type = "dynamic"`` block.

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
    boundary = _boundary(src, doc)
    loads = _loads(src, doc)
    raw = _analysis_tables(src, doc)
    spec = ModelSpec(src, folder or Path("."), top["title"], top["element"], top["thickness"], top["subproblem"],
                     geometry, material, boundary, loads, [], drilling=top["drilling"],
                     bending_strain=top["bending_strain"], membrane=top["membrane"])
    runner = None
    multibody = any(k in doc for k in MULTIBODY_TABLES)
    if multibody or any(isinstance(a, dict) and a.get("type") == "dynamic" for a in raw):
        runner = dynamics_hook(doc, src, spec)
    # the non-dynamic blocks of a file with rigid bodies and joints: the runner's (DynamicRunner.block)
    blocks = runner.block if multibody and runner is not None else None
    counts = _type_counts(raw)
    names: set[str] = set()
    for i, a in enumerate(raw):
        spec.analyses.append(_analysis(src, doc, top, i, a, counts, names, runner, blocks))
    return spec


def _boundary(src: Source, doc: dict) -> dict:
    """The [boundary] table: per edge or node set, its coordinate list or its letter code."""
    boundary = {}
    if "boundary" in doc:
        for k, v in _table(src, "boundary", doc["boundary"]).items():
            letters = EDGE_LETTERS if k in ("x0", "y0", "x1", "y1") else SET_LETTERS
            if isinstance(v, list):
                boundary[k] = Coordinates()(src, f"boundary.{k}", v)
            else:
                boundary[k] = Choice(*letters, upper=True)(src, f"boundary.{k}", v)
    return boundary


def _loads(src: Source, doc: dict) -> list:
    """The [[load]] tables, each with its type and key path."""
    loads = []
    raw_loads = doc.get("load", [])
    if not isinstance(raw_loads, list):
        raise src.error("load", "must be an array of tables [[load]]")
    for i, ld in enumerate(raw_loads):
        p = f"load[{i}]"
        ld = _table(src, p, ld, "[load]")
        kind, schema = _typed(src, p, ld, LOADS, LOAD_TYPES, "load")
        loads.append({"type": kind, "path": p, **_fields(src, p, ld, schema, also=("type",))})
    return loads


def _analysis_tables(src: Source, doc: dict) -> list:
    """The [[analysis]] array, not yet validated: at least one table."""
    raw = doc.get("analysis")
    if raw is None:
        raise src.error("", "missing [[analysis]]; allowed types: " + ", ".join(map(repr, ANALYSIS_TYPES)))
    if not isinstance(raw, list) or not raw:
        raise src.error("analysis", "must be an array of tables [[analysis]] (at least one)")
    return raw


def _type_counts(raw: list) -> dict[str, int]:
    """How many blocks of each type (a type given once names its block by the type alone)."""
    counts: dict[str, int] = {}
    for a in raw:
        if isinstance(a, dict) and isinstance(a.get("type"), str):
            counts[a["type"]] = counts.get(a["type"], 0) + 1
    return counts


def _analysis(src, doc, top, i, a, counts, names, runner, blocks) -> AnalysisSpec:
    """One validated [[analysis]] block; its name is added to ``names``.

    ``runner``: the dynamics hook's (it runs the dynamic blocks); ``blocks``: the runner's
    ``block`` in a file with rigid bodies and joints (the runners of the other blocks), else None.
    """
    p = f"analysis[{i}]"
    a = _table(src, p, a, "[analysis]")
    kind, schema = _typed(src, p, a, ANALYSES, ANALYSIS_TYPES, "analysis")
    common, settings = _block_fields(src, p, a, kind, schema, blocks is not None)
    if common["output_fields"] is not None and kind not in ("static", "nonlinear_static", "dynamic"):
        raise src.error(f"{p}.output_fields", f"is not allowed in a {kind} block; allowed: in static, "
                        "nonlinear_static and dynamic blocks (their state files); mode files hold the shapes")
    name = _block_name(src, p, i, kind, common["name"], counts, names)
    # a dynamic block moves in 3-D: the sub-problem "full" unless the block or the file names one
    sub = common["subproblem"] or (top["subproblem"] if kind != "dynamic" or "subproblem" in doc else "full")
    block_runner = runner if kind == "dynamic" else None
    if blocks is not None and kind != "dynamic":
        block_runner = blocks(src, p, kind, settings, a)
    return AnalysisSpec(i, p, kind, name, sub, common["output"], settings, block_runner, common["output_fields"])


def _block_fields(src, p, a, kind, schema, multibody):
    """The keys every block has (``ANALYSIS_COMMON``) and the block's settings; a dynamic block's
    settings are left to its runner, a block next to rigid bodies and joints takes their keys too."""
    if kind == "dynamic":
        settings = {k: v for k, v in a.items() if k not in ANALYSIS_COMMON and k != "type"}
        common = _fields(src, p, {k: v for k, v in a.items() if k in ANALYSIS_COMMON}, ANALYSIS_COMMON)
        return common, settings
    if multibody:
        schema = {**schema, **MULTIBODY_BLOCK}
    vals = _fields(src, p, a, {**ANALYSIS_COMMON, **schema}, also=("type",))
    common = {k: vals.pop(k) for k in ANALYSIS_COMMON}
    return common, vals


def _block_name(src, p, i, kind, given, counts, names) -> str:
    """The block's name (``given``, else its type, numbered if the type is not unique), added to
    ``names``: the output files are named after it."""
    name = given or (kind if counts.get(kind, 0) == 1 else f"{kind}{i + 1}")
    if name in names:
        raise src.error(f"{p}.name", f"{name!r} is used by an earlier analysis; names must be unique")
    clash = _name_clash(name, kind, names)
    if clash:
        raise src.error(f"{p}.name", clash)
    names.add(name)
    return name
