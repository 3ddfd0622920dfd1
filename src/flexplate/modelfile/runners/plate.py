"""The plate-only analysis blocks: modal (and spinning modal), static, nonlinear static, buckling."""

from __future__ import annotations

import numpy as np

from ...errors import AnalysisFailure, InputError
from ..output import _csv, _header, _write, reaction_files, reaction_lines, reaction_rows, selected, selected_fields


def _run_modal(spec, a, model, out, prog):
    from ...analysis.modal import ModalSettings, modal
    from ...post import vtk

    s = dict(a.settings)
    kind = s.pop("kind")
    spin = s.pop("spin", None)
    if kind is None:
        kind = {"transverse": "transverse", "inplane": "inplane"}.get(a.subproblem)
    kind = None if kind == "any" else kind
    if spin is not None:
        return _run_spinning_modal(spec, a, model, out, prog, spin, kind, s)
    with prog.during("modal solve"):
        res = modal(model, ModalSettings(kind=kind, **s))
    modes = [{"omega": float(o), "f": float(f), "kind": k} for o, f, k in zip(res.omega, res.f, res.kind, strict=True)]
    doc = {**_header(spec, a, model), "rigid_modes": res.rigid_modes, "modes": modes}
    files = _write(out, a, doc, lambda: _csv([(i + 1, m["omega"], m["f"], m["kind"])
                                             for i, m in enumerate(modes)], ["mode", "omega", "f", "kind"]),
                   lambda p, fmt: [vtk.write_modes(p, model, res.shapes, fmt, values=res.f)])
    lines = [f"{a.name}: {model.element.name}, {spec.mesh.n_cells} {spec.mesh.cell_type}s, {model.n_free} free dofs, "
             f"{res.rigid_modes} rigid modes"]
    lines += [f"  {i + 1:3d}  f = {m['f']:.6g} Hz  omega = {m['omega']:.6g} rad/s  {m['kind']}"
              for i, m in enumerate(modes)]
    return {"name": a.name, "type": a.type, "files": files, "f": [m["f"] for m in modes]}, lines


def _run_spinning_modal(spec, a, model, out, prog, spin, kind, s):
    """A modal block with ``spin``: the centrifugal equilibrium, then the modes about it."""
    from ...analysis.spinning import spinning_modes
    from ...post import vtk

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
                   lambda p, fmt: [vtk.write_modes(p, model, shapes, fmt, values=omega / (2 * np.pi), about=res.q)])
    lines = [f"{a.name}: spinning at {W:.6g} rad/s ({'with' if spin['coriolis'] else 'without'} Coriolis), "
             f"{model.n_free} free dofs, {res.rigid_modes} rigid modes"]
    lines += [f"  {i + 1:3d}  f = {m['f']:.6g} Hz  omega = {m['omega']:.6g} rad/s  {m['kind']}"
              for i, m in enumerate(modes)]
    return {"name": a.name, "type": a.type, "files": files, "f": [m["f"] for m in modes]}, lines


def _run_static(spec, a, model, out, prog):
    from ...analysis.static import linear_static
    from ...loads import evaluate_loads
    from ...post import vtk
    from ...results.fields import linear_static_fields
    from ...results.reactions import reaction_resultants, support_reactions

    terms = [t for _, t in spec.load_terms]
    f, _ = evaluate_loads(model, terms, model.q0)
    u = linear_static(model, f, a.settings["solver"])
    prog.step("linear solve")
    # linear theory: the reactions K u - f, their resultants about the reference configuration
    R = support_reactions(model, model.q0, terms, f_int=model.stiffness() @ u)
    res = reaction_resultants(model, model.q0, R)
    d = vtk.increment_displacements(model, u)
    P = spec.mesh.points
    doc = {**_header(spec, a, model), "max_displacement": float(np.linalg.norm(d, axis=1).max()),
           "displacement": d, "reactions": {k: r.as_dict() for k, r in res.items()}}
    point_data, cell_data, ext = linear_static_fields(model, u, R)
    point_data, cell_data = selected(a, point_data, cell_data)
    if ext is not None:
        doc["extremes"] = ext
    files = _write(out, a, doc,
                   lambda: _csv([(i, *map(float, P[i]), *map(float, d[i])) for i in range(len(P))],
                                ["node", "x", "y", "z", "ux", "uy", "uz"]),
                   lambda p, fmt: [vtk.write_point_data(p, spec.mesh, point_data, fmt, cell_data)])
    files += reaction_files(out, a, reaction_rows(1, 1.0, res))
    return ({"name": a.name, "type": a.type, "files": files, "max_displacement": doc["max_displacement"],
             "reactions": doc["reactions"], **({"extremes": doc["extremes"]} if "extremes" in doc else {})},
            [f"{a.name}: linear static, max |u| = {doc['max_displacement']:.6g} m ({model.n_free} free dofs)"]
            + reaction_lines(res))


def _run_nonlinear(spec, a, model, out, prog):
    from ...analysis.nonlinear import ConvergenceError, NewtonSettings, solve_static
    from ...post import vtk
    from ...results.fields import series_fields
    from ...results.reactions import path_resultants
    from ...results.resultants import extremes, resultants_at

    terms = [t for _, t in spec.load_terms]
    kernel = model.kernel
    state = kernel.state()  # the DKT's nodal frames: the model's reference for the blocks after this one
    failure = None
    try:
        path = solve_static(model, terms, NewtonSettings(**a.settings),
                            progress=lambda lam: prog.step(f"load factor {lam:.4g}"))
    except ConvergenceError as exc:
        if exc.partial is None:
            raise
        failure, path = str(exc), exc.partial  # write the converged increments, then report
    finally:
        kernel.set_state(state)
    lam = [float(v) for v in path.load_factors]
    reactions = path_resultants(model, path, terms)
    fields = series_fields(model, path.states, path.frames)
    series = selected_fields(a, fields)
    umax = [float(np.linalg.norm(vtk.displacements(model, q), axis=1).max()) for q in path.states]
    iters = [len(h) for h in path.residuals]
    final = vtk.displacements(model, path.q)
    doc = {**_header(spec, a, model), "load_factors": lam, "max_displacement": umax, "iterations": iters,
           "final_displacement": final, "status": "failed" if failure else "completed",
           "reactions": {k: r.as_dict() for k, r in reactions[-1].items()},
           "reactions_note": "at the last converged state; every state's in the _reactions.csv"}
    if fields is not None:
        doc["extremes"] = extremes(model, resultants_at(model, path.states[-1], path.frames[-1]))
    if failure:
        doc["error"] = failure
    files = _write(out, a, doc,
                   lambda: _csv([(k, lam[k], umax[k], iters[k]) for k in range(len(lam))],
                                ["step", "load_factor", "max_displacement", "iterations"]),
                   lambda p, fmt: vtk.write_series(p.parent, a.name, model, path.states, lam, fmt, series))
    files += reaction_files(out, a, [row for k, r in enumerate(reactions) for row in reaction_rows(k, lam[k], r)])
    summary = {"name": a.name, "type": a.type, "files": files, "load_factors": lam, "reactions": doc["reactions"],
               **({"extremes": doc["extremes"]} if "extremes" in doc else {})}
    if failure:
        raise AnalysisFailure(f"{failure}; the {len(lam) - 1} converged increments are written", summary)
    return (summary, [f"{a.name}: nonlinear static, {len(lam) - 1} increments to load factor {lam[-1]:.6g}, "
                      f"max |u| = {umax[-1]:.6g} m"] + reaction_lines(reactions[-1]))


def _run_buckling(spec, a, model, out, prog):
    from ...analysis.buckling import linear_buckling
    from ...post import vtk

    with prog.during("buckling eigenproblem"):
        res = linear_buckling(model, [t for _, t in spec.load_terms], a.settings["n_modes"], a.settings["solver"])
    modes = [{"load_factor": float(v)} for v in res.load_factors]
    doc = {**_header(spec, a, model), "modes": modes, "buckles": res.buckles, "verdict": res.message,
           "reversed_load_factors": [float(v) for v in res.reversed_factors]}
    files = _write(out, a, doc, lambda: _csv([(i + 1, m["load_factor"]) for i, m in enumerate(modes)],
                                             ["mode", "load_factor"]),
                   (lambda p, fmt: [vtk.write_modes(p, model, res.shapes, fmt, values=res.load_factors,
                                                    value_name="load_factor")]) if res.buckles else None)
    lines = [f"{a.name}: linear buckling, {res.message}"] + [f"  {i + 1:3d}  load factor {m['load_factor']:.6g}"
                                                           for i, m in enumerate(modes)]
    return {"name": a.name, "type": a.type, "files": files, "load_factors": [m["load_factor"] for m in modes]}, lines
