"""The dynamic analysis block (``type = "dynamic"``): validation, the system it integrates
(plate or plate with rigid bodies and joints), checkpoints and output."""

from __future__ import annotations

import time
import zipfile
from pathlib import Path

import numpy as np

from ...elements.base import DiscreteGradient, NodeRotations, capable
from ...errors import AnalysisFailure, ElementMeshError, FlexplateError, InputError
from ...system import scaled_to_speed
from ..bodies import _nearest_nodes
from ..checks import _check_loads, _check_output_packages
from ..output import _csv, _header, _write, reaction_files, reaction_rows, selected_fields
from ..schema import ANALYSIS_COMMON, MAX_STEPS, _dynamic_schema, _fields
from .joints import _initial_velocity, _JointAssembly, _prescribed_motion, _system
from .multibody import _REACTIONS_NOTE, MultibodyBlock, write_body_files


def _fingerprint(doc: dict, block: dict) -> str:
    """What a checkpoint depends on: the document without titles and other analyses, and the
    block without ``t_end`` (a resumed run may go further), its outputs and checkpoint interval."""
    import hashlib
    import json

    base = {k: v for k, v in doc.items() if k not in ("analysis", "title")}
    blk = {k: v for k, v in block.items() if k not in ("t_end", "output", "checkpoint_every")}
    return hashlib.sha256(json.dumps([base, blk], sort_keys=True, default=str).encode()).hexdigest()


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
        if s["scheme"] != "generalized-alpha":
            for key in ("rho_inf", "method", "predictor", "newton"):
                if key in block:
                    raise src.error(f"{p}.{key}", f"{key} applies to scheme = 'generalized-alpha' only (the "
                                    f"{s['scheme']} scheme is a midpoint rule, without parameters)")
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
        from ...analysis.dynamic import rigid_velocity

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
            raise src.error(where if isinstance(exc, ElementMeshError) else "boundary", str(exc)) from None
        if s["scheme"] == "energy-momentum" and not isinstance(model.layout, DiscreteGradient):
            raise src.error(f"{p}.scheme", f"'energy-momentum' is not allowed for element {model.element.name!r}; "
                            f"allowed: the elements of constant mass with a discrete gradient "
                            f"({', '.join(capable(DiscreteGradient))}), or scheme = 'energy-conserving' (every "
                            "element) or 'generalized-alpha'")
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
                if isinstance(model.kernel, NodeRotations) and "rz" in names:
                    why = (" (drilling = 0 fixes the DKT's drilling rotation rz: a spin about the plate normal "
                           "needs drilling > 0)")
                raise src.error(f"{p}.initial_velocity", f"the rigid velocity moves fixed coordinates {names} "
                                f"of {len(set(bad // nd))} node(s){why}; a rigid initial velocity must vanish at "
                                "the supports and pins (e.g. origin at the pin and v = [0, 0, 0])")
        _check_loads(src, model, spec.load_terms)
        _check_output_packages(src, p, a.output)
        from ...solvers import resolve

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
        src, p = spec.source, a.path
        s = self.blocks[a.index] if s is None else s
        if a.subproblem != "full":
            raise src.error(f"{p}.subproblem" if f"{p}.subproblem" in src.lines else "subproblem",
                            f"{a.subproblem!r} is not allowed with rigid bodies and joints; allowed: 'full' (the "
                            "joints move the plate in 3-D)")
        assembly = _JointAssembly(src, spec.mesh, model, self.bodies)
        for d in self.joints:
            assembly.add(d)
        self.groups[a.index] = assembly.groups
        presc = {k for k, b in enumerate(self.bodies) if b["prescribed"] is not None}
        system = _system(src, spec, model, assembly.bodies, assembly.joints, s, presc)
        v = _initial_velocity(system, self.bodies, presc, v0, s)
        return system, v, _prescribed_motion(system, self.bodies, presc)

    # -- the run -------------------------------------------------------------------------
    def _system_history(self, system, a, res, times):
        """The reactions of every saved state of a run with rigid bodies and joints (supports,
        drives and joints: ``multibody.reaction_table``), inertia included; None when a resumed
        checkpoint of an earlier version lacks the accelerations or multipliers."""
        from ...results.reactions import constrained_reactions
        from .multibody import reaction_table

        if len(res.a) != len(res.q) or len(res.mu) != len(res.q) or any(x is None for x in res.a) \
                or (system.n_constraints and any(m is None for m in res.mu)):
            return None
        keep, out = system.state(), []
        try:
            for q, v, acc, mu, frames, t in zip(res.q, res.v, res.a, res.mu, res.frames, times):
                if frames is not None:
                    system.set_state(frames)
                R = constrained_reactions(system, q, mu, v=v, a=acc, t=t)
                out.append(reaction_table(self, system, a, q, mu, R, t))
        finally:
            if keep is not None:
                system.set_state(keep)
        return out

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
        from ...analysis.dynamic import DynamicsError, DynamicSettings, integrate
        from ...io import write_json
        from ...post import vtk
        from ...results.fields import series_fields
        from ...results.reactions import history_resultants
        from ...results.resultants import extremes, has_resultants, resultants_at

        s = self.blocks[a.index]
        model, pins, record, v0, system, prescribed = self.prepared[a.index]
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        settings = DynamicSettings(dt=s["dt"], t_end=s["n_steps"] * s["dt"], rho_inf=s["rho_inf"],
                                   method=s["method"], tol=s["tol"], max_iter=s["max_iter"], max_cuts=s["max_cuts"],
                                   rayleigh=s["rayleigh"], save_every=s["save_every"], solver=s["solver"],
                                   energy_tol=s["energy_tol"], energy_step_tol=s["energy_step_tol"],
                                   velocity_tol=s["velocity_tol"], predictor=s["predictor"], newton=s["newton"],
                                   scheme=s["scheme"])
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
                                              "ramp_time", "checkpoint_every", "energy_tol", "energy_step_tol",
                                              "velocity_tol", "predictor", "newton", "scheme")},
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
        reactions = (history_resultants(model, res, times) if system is None
                     else self._system_history(system, a, res, times))
        if reactions is not None:
            doc["reactions"] = {k: r.as_dict() for k, r in reactions[-1].items()}
            doc["reactions_note"] = (("" if system is None else _REACTIONS_NOTE + "; ")
                                     + "at the last saved state, inertia included; every saved state's: _reactions.csv")
        if has_resultants(model.kernel):
            doc["extremes"] = extremes(model, resultants_at(model, plate_q[-1], res.frames[-1]))
            doc["extremes_note"] = "at the last saved state"
        files = _write(out, a, doc, lambda: _csv(rows, header),
                       lambda _p, fmt: vtk.write_series(out, a.name, model, plate_q, times, fmt, selected_fields(
                           a, series_fields(model, plate_q, res.frames)), elastic=True)
                       + write_body_files(out, a.name, system, res.q, times, fmt, res.v))
        files += [str(Path(f).relative_to(out)) for f in (ckpt, meta)]
        if reactions is not None:
            files += reaction_files(out, a, [row for j, r in enumerate(reactions)
                                             for row in reaction_rows(k_saved[j], times[j], r)], "t")
        summary = {"name": a.name, "type": a.type, "files": files,
                   "t_end": float(res.t[-1]), "steps": len(res.t) - 1, "energy_drift": drift,
                   "energy_balance": doc["energy"]["balance"], "resumed_from_step": start or None,
                   **{k: doc[k] for k in ("reactions", "extremes") if k in doc}}
        if failure:
            raise AnalysisFailure(f"{failure}; the {len(res.t) - 1} steps to t = {res.t[-1]:.6g} s are written",
                                  summary)
        bal = f", energy balance {doc['energy']['balance']:.3g} of the potential released" if released > 0 else ""
        how = s["scheme"] if s["scheme"] != "generalized-alpha" else f"{s['method']}, rho_inf = {s['rho_inf']:g}"
        lines = [f"{a.name}: dynamic ({how}), {len(res.t) - 1} steps of "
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
    from ...analysis.modal import ModalSettings, modal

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
    v, node = scaled_to_speed(phi, model.kernel.node_translations(phi), A)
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


def _system_modal_velocity(src, path, system, iv, body_names):
    """The modal part of ``initial_velocity = {mode = k, amplitude = A}`` in a file with rigid bodies
    and joints: the k-th elastic mode of the whole constrained system about its unloaded reference
    state (``system_modal(system, system.q0)``; it satisfies ``G phi = 0``), scaled so that the
    largest translation speed of a plate node or a body's centre is A [m/s], its largest translation
    component positive. Returns the system velocity and the mode's data (``initial_mode``)."""
    from ...analysis.constrained import SystemModalSettings, system_modal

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
    v, at = scaled_to_speed(phi, u, A)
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
