"""The core's subcommands: ``modal`` (with ``--spin``), ``ritz``, ``run``, ``view``, ``example``.

Each has an ``add_*_parser(sub)`` that defines its options and a ``cmd_*(args)`` that runs it
and returns the exit code. Nothing here imports the paper's package: ``--hotint-fd`` reaches it
through the command line's paper layer (``cli/paper.py``), and only when given.
"""

from __future__ import annotations

from ..errors import FlexplateError
from .args import (
    _add_material,
    _add_solver,
    _float,
    _mesh_arg,
    _mesh_format,
    _option,
    _positive_int,
    _resolve_material,
    _set_bc,
    _use_solver,
)


def add_modal_parser(sub):
    """``flexplate modal``: its options."""
    p = sub.add_parser("modal", help="eigenfrequencies of a rectangular plate")
    p.add_argument("--element", default=None,
                   help="element (default dkt-batoz on triangles, the one that converges at O(h^2) for every "
                        "boundary condition (docs/elements.md#orders); ancf-tp on a quad mesh file)")
    p.add_argument("--mesh", type=_mesh_arg, default=None,
                   help="N for an N x N mesh (default 8; --nx, --ny override it), or a mesh file (meshio)")
    p.add_argument("--set-bc", type=_set_bc, action="append", default=[], metavar="NODESET=L",
                   help="condition F/S/C on any node set of the mesh (repeatable), e.g. boundary=C")
    p.add_argument("--nx", type=_positive_int, default=None,
                   help="cells along x of the generated rectangle (default: --mesh N, else 8)")
    p.add_argument("--ny", type=_positive_int, default=None,
                   help="cells along y of the generated rectangle (default: --mesh N, else --nx)")
    p.add_argument("--bc", default="FFFF",
                   help="four letters F/S/C for the edges x=0, y=0, x=a, y=b (default FFFF: free)")
    p.add_argument("--modes", type=_positive_int, default=10,
                   help="number of elastic modes to compute, rigid-body modes not counted (default 10)")
    p.add_argument("--inplane", action="store_true", help="in-plane vibration (default transverse)")
    p.add_argument("--pattern", default=None,
                   help="triangle pattern of the generated rectangle: /, \\, diamond, star (default diamond)")
    p.add_argument("--size", nargs=2, type=_float, default=(1.0, 1.0), metavar=("A", "B"),
                   help="side lengths a along x and b along y of the generated rectangle [m] (default 1 1; "
                        "a mesh file brings its own)")
    p.add_argument("--option", type=_option, action="append", default=[], metavar="NAME=VALUE",
                   help="element option (repeatable), e.g. mass_rule=3 (ANCF: the paper's ANCFfp mass), "
                        "curvature=unit-normal (ancf-tp)")
    p.add_argument("--spin", type=_float, default=None, metavar="W",
                   help="spin rate [rad/s] about the plate normal through the origin: modes seen in the turning "
                        "frame about the centrifugally stretched state (3-D problem), with the Coriolis coupling")
    p.add_argument("--no-coriolis", action="store_true", help="with --spin: without the Coriolis coupling")
    p.add_argument("--hotint-fd", type=_float, default=None, metavar="NUMDIFFEPSI",
                   help="ancf-fp: the stiffness as HOTINT's forward-difference Jacobian with this step instead of "
                        "the exact tangent (the paper's runs: 1e-9 free, 2e-9 supported plates, with "
                        "--option mass_rule=3; docs/reproduction.md#hotint-fd)")
    _add_material(p)
    _add_solver(p)
    p.add_argument("--json", default=None, help="write the result as JSON to this file")
    p.add_argument("--vtu", default=None, help="write the mode shapes (with their frequencies) to this .vtu/.xdmf")


def _normalized(model, omega, kinds) -> list[float]:
    """Each omega over the section's frequency scale on the rectangle's length a (bending:
    pi^2 sqrt(D / (rho h a^4)), in-plane modes: sqrt(E / (rho a^2 (1 - nu^2)))): the column
    Omega of a generated rectangle, the normalization of the paper's tables."""
    a = model.mesh.size[0]
    return [float(o) / model.section.frequency_scale(a, k) for o, k in zip(omega, kinds, strict=True)]


def _modes_table(rows, normalized: bool = True):
    """The printed table of modes from rows ``(Omega, omega, f, kind)``; without ``normalized``
    (a mesh file: the paper's ``Omega`` refers to a rectangle's edge length) no Omega column."""
    head = f"{'No.':>4} " + (f"{'Omega':>12} " if normalized else "")
    lines = [head + f"{'omega [rad/s]':>15} {'f [Hz]':>13}  kind"]
    for i, (Om, om, f, kind) in enumerate(rows, 1):
        lines.append(f"{i:>4} " + (f"{Om:12.6f} " if normalized else "") + f"{om:15.6g} {f:13.6g}  {kind}")
    return "\n".join(lines)


def _supports(bc: str, set_bc, from_file: bool) -> str:
    """The supports as the header names them: the edge letters of a generated rectangle (x0, y0,
    x1, y1) and the node-set conditions; for a mesh file only what was given."""
    sets = ", ".join(f"{name}={letter}" for name, letter in set_bc)
    if not from_file:
        return bc + (f", {sets}" if sets else "")
    parts = ([f"edges {bc}"] if bc != "FFFF" else []) + ([sets] if sets else [])
    return ", ".join(parts) or "no supports"


def _modal_problem(args):
    """The subproblem of ``flexplate modal`` (``transverse``, ``inplane`` or ``full`` with
    ``--spin``), after the checks of the options that exclude one another."""
    sub = "inplane" if args.inplane else "transverse"
    if args.spin is not None:
        if args.inplane:
            raise FlexplateError("--spin and --inplane are not allowed together: a spinning plate's modes are those "
                                 "of the 3-D problem (in-plane and transverse coupled)")
        sub = "full"
    elif args.no_coriolis:
        raise FlexplateError("--no-coriolis needs --spin W")
    if args.hotint_fd is not None and args.spin is not None:
        raise FlexplateError("--hotint-fd and --spin are not allowed together: the emulated stiffness is HOTINT's "
                             "about the flat reference state")
    return sub


def _modal_mesh(args):
    """The mesh, element class, size, label and JSON ``mesh`` entry of ``flexplate modal``."""
    from ..elements.base import element_class
    from ..mesh import rectangle_quads, rectangle_triangles

    a, b = args.size
    if isinstance(args.mesh, str):
        from ..elements.base import default_triangle
        from ..meshio_io import read_mesh

        if args.nx or args.ny or args.pattern:
            raise FlexplateError("--nx, --ny and --pattern describe a generated rectangle; not allowed with a mesh file")
        mesh = read_mesh(args.mesh)
        cls = element_class(args.element or (default_triangle(mesh) if mesh.cell_type == "triangle" else "ancf-tp"))
        a, b = mesh.size
        slit = f", a slit of {len(mesh.slit_pairs)} coincident node pairs" if len(mesh.slit_pairs) else ""
        label = f"{args.mesh} ({mesh.n_cells} {mesh.cell_type}s{slit})"
        mesh_json = {"file": args.mesh, "nodes": mesh.n_nodes, "cells": mesh.n_cells, "cell_type": mesh.cell_type,
                     "slit_pairs": mesh.slit_pairs.tolist()}
        return mesh, cls, (a, b), label, mesh_json
    from ..mesh import DEFAULT_PATTERN

    cls = element_class(args.element or "dkt-batoz")
    nx = args.nx or args.mesh or 8
    ny = args.ny or args.mesh or nx
    if cls.cell_type == "triangle":
        pattern = args.pattern or DEFAULT_PATTERN
        mesh = rectangle_triangles(nx, ny, a, b, pattern=pattern)
    else:
        pattern = "quad"
        mesh = rectangle_quads(nx, ny, a, b)
    return mesh, cls, (a, b), f"{nx}x{ny} ({pattern})", {"nx": nx, "ny": ny, "pattern": pattern}


def cmd_modal(args):
    """``flexplate modal``: the modes of a plate (about its spinning state with ``--spin``)."""
    from ..analysis.modal import ModalSettings, modal
    from ..io import write_json
    from ..material import Material, Section
    from ..model import Model

    bc = args.bc.upper()
    sub = _modal_problem(args)
    mesh, cls, (a, b), label, mesh_json = _modal_mesh(args)
    _resolve_material(args, "modal")
    section = Section(Material(args.E, args.nu, args.rho), args.thickness)
    model = Model(mesh, cls, section, bc, sub, node_set_bcs=dict(args.set_bc), element_options=dict(args.option))
    root = _use_solver(args)
    if args.spin is not None:
        return _spinning_modal(args, model, label, mesh_json, root)
    extra = None
    if args.hotint_fd is not None:
        # the core's commands' one road to the paper's package, taken only on request
        from . import paper

        extra = paper.hotint_stiffness(model, args.hotint_fd)
    from ..progress import Progress

    with Progress(0, label="modal", delay=5.0).during("eigensolve"):  # a line every 10 s of a solve past 5 s
        res = modal(model, ModalSettings(n_modes=args.modes, kind="inplane" if args.inplane else "transverse",
                                         solver=args.solver), extra_stiffness=extra)
    if not root:
        return 0
    from_file = isinstance(args.mesh, str)
    print(f"{cls.name}, {label}, {_supports(bc, args.set_bc, from_file)}, {sub}: {model.n_subproblem_dofs} dofs "
          f"({model.n_free} free), {res.rigid_modes} rigid modes"
          + ("" if extra is None else f", HOTINT's finite-difference stiffness (numdiffepsi {args.hotint_fd:g})"))
    Om = _normalized(model, res.omega, res.kind)
    print(_modes_table(zip(Om, res.omega, res.f, res.kind), normalized=not from_file))
    if args.vtu:
        from ..post import vtk

        vtk.write_modes(args.vtu, model, res.shapes, _mesh_format(args.vtu), values=res.f)
    if args.json:
        write_json(args.json, {
            "element": cls.name, "options": model.element_options, "bc": bc, "node_set_bcs": dict(args.set_bc),
            "mesh": mesh_json,
            "size": [a, b], "thickness": args.thickness,
            "material": {"E": args.E, "nu": args.nu, "rho": args.rho},
            "dofs": model.n_subproblem_dofs, "free_dofs": model.n_free, "rigid_modes": res.rigid_modes,
            "solver": res.timings.get("backend"), "hotint_numdiffepsi": args.hotint_fd,
            "modes": [{**({} if from_file else {"Omega": float(O)}), "omega": float(o), "f": float(f), "kind": k}
                      for O, o, f, k in zip(Om, res.omega, res.f, res.kind, strict=True)],
        })
    return 0


def _spinning_modal(args, model, label, mesh_json, root):
    """``flexplate modal --spin W``: the centrifugal equilibrium, then the modes about it."""
    import numpy as np

    from ..analysis.spinning import spinning_modes
    from ..io import write_json
    from ..progress import Progress

    W = args.spin
    prog = Progress(0, label=f"spinning at {W:g} rad/s", delay=1.0)  # a long solve says where it is
    try:
        res = spinning_modes(model, W, n_modes=args.modes, coriolis=not args.no_coriolis,
                             modal_settings={"solver": args.solver}, progress=prog.step)
    finally:
        prog.close()
    axis, omega, kinds = tuple(res.axis), res.omega, res.kind
    if not root:
        return 0
    from_file = isinstance(args.mesh, str)
    through = ("its centroid" if not model.fixed_mask.any() else "the origin")
    print(f"{model.element.name}, {label}, {_supports(model.bc, args.set_bc, from_file)}, spinning at {W:g} rad/s "
          f"about the normal through {through} ({'without' if args.no_coriolis else 'with'} Coriolis), seen in the "
          f"turning frame: {model.n_free} free dofs, {res.rigid_modes} rigid modes"
          + ("" if from_file else " (Omega = omega / omega_0 of the plate at rest)"))
    print(_modes_table(zip(_normalized(model, omega, kinds), omega, omega / (2 * np.pi), kinds), normalized=not from_file))
    if args.json:
        write_json(args.json, {
            "element": model.element.name, "options": model.element_options, "bc": model.bc, "mesh": mesh_json,
            "spin": {"rate": W, "axis": list(axis), "centre": res.centre.tolist(), "coriolis": not args.no_coriolis,
                     "stretch": res.stretch},
            "thickness": args.thickness, "material": {"E": args.E, "nu": args.nu, "rho": args.rho},
            "free_dofs": model.n_free, "rigid_modes": int(res.rigid_modes),
            "modes": [{"omega": float(o), "f": float(o / (2 * np.pi)), "kind": k} for o, k in zip(omega, kinds)],
        })
    return 0


def add_ritz_parser(sub):
    """``flexplate ritz``: its options."""
    p = sub.add_parser("ritz", help="Rayleigh-Ritz reference frequencies (the paper's Analytic columns)")
    p.add_argument("--bc", default="FFFF",
                   help="four letters F/S/C for the edges x=0, y=0, x=a, y=b (default FFFF: free; in-plane: F/C)")
    p.add_argument("--modes", type=_positive_int, default=10,
                   help="number of elastic modes, rigid-body modes not counted (default 10)")
    p.add_argument("--inplane", action="store_true", help="in-plane (plane stress) vibration (default transverse)")
    p.add_argument("--degree", type=_positive_int, default=15,
                   help="highest polynomial exponent per direction of the trial functions, boundary factor "
                        "included (default 15; higher: more accurate and slower)")
    p.add_argument("--size", nargs=2, type=_float, default=(1.0, 1.0), metavar=("A", "B"),
                   help="side lengths a along x and b along y [m] (default 1 1; 1e-3 <= b/a <= 1e3)")
    _add_material(p)
    p.add_argument("--json", default=None, help="write the result as JSON to this file")


def cmd_ritz(args):
    """``flexplate ritz``: the Rayleigh-Ritz reference frequencies."""
    import numpy as np

    from ..io import write_json
    from ..material import Material, Section
    from ..reference import ritz

    a, b = args.size
    for name, v in (("a", a), ("b", b)):
        if not 1e-30 <= v <= 1e30:
            raise FlexplateError(f"--size {name} = {v!r} is not allowed; allowed: a length, 1e-30 <= {name} <= 1e30 [m]")
    if not 1e-3 <= b / a <= 1e3:
        raise FlexplateError(f"--size {a!r} {b!r}: b / a = {b / a:.3g} is not allowed; allowed: 1e-3 <= b / a <= 1e3 "
                             "(the Ritz series' accuracy)")
    _resolve_material(args, "ritz")
    mat = Material(args.E, args.nu, args.rho)
    sec = Section(mat, args.thickness)
    fn = ritz.ritz_inplane if args.inplane else ritz.ritz_transverse
    try:
        r = fn(args.bc.upper(), aspect=b / a, nu=mat.nu, degree=args.degree, n_modes=args.modes)
    except ValueError as exc:  # the reference module validates its own input
        raise FlexplateError(str(exc)) from None
    omega = np.asarray(r.omega(mat.E, mat.nu, mat.rho, sec.thickness, a))
    kind = "inplane" if args.inplane else "transverse"
    print(f"Rayleigh-Ritz, degree {args.degree}, {args.bc.upper()}, {kind}, b/a = {b / a:g}")
    print(_modes_table((O, o, o / (2 * np.pi), kind) for O, o in zip(r.Omega, omega)))
    if args.json:
        write_json(args.json, {
            "element": "ritz", "bc": args.bc.upper(), "mesh": {"degree": args.degree},
            "size": [a, b], "thickness": sec.thickness,
            "material": {"E": mat.E, "nu": mat.nu, "rho": mat.rho},
            "dofs": None, "rigid_modes": r.rigid_modes,
            "modes": [{"Omega": float(O), "omega": float(o), "f": float(o / (2 * np.pi)), "kind": kind}
                      for O, o in zip(r.Omega, omega)],
        })
    return 0


def add_run_parser(sub):
    """``flexplate run``: its options."""
    p = sub.add_parser("run", help="run a TOML model file (docs/model-format.md)")
    p.add_argument("model", help="the model file (.toml)")
    p.add_argument("--out", default=None, help="output folder (default ./<model name>-results)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--resume", action="store_true",
                   help="dynamic blocks continue from their checkpoints OUT/<name>.ckpt (same result as one run)")


def cmd_run(args):
    """``flexplate run``: a model file's analyses."""
    from ..modelfile import run_file

    run_file(args.model, args.out, quiet=args.quiet, resume=args.resume, echo=print)
    return 0


def add_example_parser(sub):
    """``flexplate example``: its options."""
    p = sub.add_parser("example", help="run a nonlinear static or dynamic example with its checks")
    p.add_argument("name", nargs="?", default=None, help="example name (see --list; without a name: the list)")
    p.add_argument("--list", action="store_true", help="list the examples")
    p.add_argument("--element", default=None, help="element (default: the example's first)")
    p.add_argument("--mesh", type=_positive_int, default=None, help="cells along the plate (default per example)")
    p.add_argument("--option", type=_option, action="append", default=[], metavar="NAME=VALUE",
                   help="element option (repeatable; the examples that take them), e.g. bending_strain=eq2")
    p.add_argument("--json", default=None, help="write the checks and series as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress (else shown after 1 s, on stderr)")


def cmd_example(args):
    """``flexplate example``: an example run with its checks; exit code 1 if a check fails."""
    from ..examples import registry
    from ..io import write_json

    reg = registry()
    if args.list or args.name is None:
        for ex in reg.values():
            print(f"{ex.name:<10} {ex.summary} (elements: {', '.join(ex.elements)}; mesh {ex.default_mesh})")
        return 0
    if args.name not in reg:
        raise FlexplateError(f"unknown example {args.name!r}; allowed: {', '.join(reg)}")
    ex = reg[args.name]
    element = args.element or ex.elements[0]
    if element not in ex.elements:
        raise FlexplateError(f"example {ex.name!r} does not run element {element!r}; allowed: {', '.join(ex.elements)}")
    from ..progress import Progress

    options = ex.element_options(element, args.option)
    prog = Progress(0, args.quiet, label=ex.name, delay=1.0)
    try:
        result = ex.run(element=element, mesh=args.mesh or ex.default_mesh, progress=prog.step, **options)
    finally:
        prog.close()
    result["options"] = options
    shown = "".join(f", {k} = {v}" for k, v in options.items())
    print(f"{ex.name} ({result['element']}{shown}, mesh {result['mesh']}):")
    for c in result["checks"]:
        mark = "ok  " if c["passed"] else "FAIL"
        print(f"  {mark} {c['what']}: {c['measured']:.6g} (reference {c['reference']:.6g}, tolerance "
              f"{c['tolerance']:.2g}{' relative' if c['relative'] else ''})")
    if args.json:
        write_json(args.json, result)
    return 0 if all(c["passed"] for c in result["checks"]) else 1


def add_view_parser(sub):
    """``flexplate view``: its options."""
    p = sub.add_parser("view", help="render a mode or a deformed state of a result .vtu to PNG, or a .pvd "
                                    "series to an animated GIF or MP4")
    p.add_argument("result", help="a .vtu written by flexplate run, or a .pvd series (dynamic, nonlinear static)")
    p.add_argument("--mode", type=_positive_int, default=None, help="mode number (default: the state, or mode 1)")
    p.add_argument("--out", default=None, help="PNG file (a series: .gif or .mp4; default beside the result)")
    p.add_argument("--fps", type=float, default=10.0, help="frames per second of a series' animation (default 10)")
    p.add_argument("--field", default=None, metavar="NAME[:K]",
                   help="colour by this point or cell array (component K from 0; a vector without K: its "
                        "magnitude), e.g. von_mises_top, bending_moment:0")


def cmd_view(args):
    """``flexplate view``: a result rendered to PNG, a series to GIF or MP4."""
    from ..errors import InputError
    from ..io import check_writable
    from ..post.view import render

    if str(args.result).lower().endswith(".pvd"):
        from ..post.animate import animate

        if args.mode is not None:
            raise InputError(f"--mode {args.mode} is not allowed with a series {args.result!r} (its steps are "
                             "states); allowed: no --mode")
        if args.out is not None:
            check_writable(args.out)
        print(animate(args.result, args.out, field=args.field, fps=args.fps))
        return 0
    print(render(args.result, args.mode, args.out, field=args.field))
    return 0
