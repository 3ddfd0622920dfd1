"""Output files of a run: the files of each block, name clashes, CSV text, atomic writes."""

from __future__ import annotations

from pathlib import Path

#: files of the output folder that belong to the run, not to an analysis block
RESERVED_FILES = ("summary.json", ".flexplate-manifest.json", ".flexplate.lock")


def block_files(name: str, kind: str, output=("json", "csv", "vtu", "xdmf")) -> list[str]:
    """The files an analysis block named ``name`` writes (its series steps aside:
    ``series_pattern``)."""
    files = [f"{name}.{fmt}" for fmt in output]
    if kind in ("dynamic", "nonlinear_static", "any") and "vtu" in output:
        files += [f"{name}.pvd", f"{name}_bodies.pvd"]
    if kind in ("static", "nonlinear_static", "dynamic", "any"):
        # the rigid bodies of a file with [[rigid_body]] tables (vtu: their series, xdmf: one file)
        files += [f"{name}_bodies.{fmt}" for fmt in output if fmt in ("vtu", "xdmf")
                  and not (fmt == "vtu" and kind != "static")]
    if kind in ("static", "nonlinear_static", "dynamic", "any") and "csv" in output:
        files.append(f"{name}_reactions.csv")
    if kind in ("dynamic", "any"):
        files += [f"{name}.ckpt", f"{name}.ckpt.json"]
    return files


def series_pattern(name: str) -> str:
    """Glob of a block's per-step ``.vtu`` files."""
    return f"{name}_[0-9][0-9][0-9][0-9].vtu"


def series_patterns(name: str) -> list[str]:
    """Globs of a block's per-step ``.vtu`` files: the plate's and its rigid bodies'."""
    return [series_pattern(name), series_pattern(f"{name}_bodies")]


def _name_clash(name: str, kind: str, earlier) -> str | None:
    """Why the block name ``name`` would write over another block's (or the run's) files, or None."""
    import fnmatch

    mine = set(block_files(name, "any"))
    for f in RESERVED_FILES:
        if f in mine:
            return f"{name!r} is not allowed: its output {f} is the run's own file; choose another name"
    for other in earlier:
        if {name, f"{name}_bodies"} & {other, f"{other}_bodies"}:
            return (f"{name!r} is not allowed: its files would collide with those of the analysis {other!r} "
                    f"(the rigid bodies' {min(name, other, key=len)}_bodies_0001.vtu, ...); choose another name")
        theirs = set(block_files(other, "any"))
        if mine & theirs or any(fnmatch.fnmatch(f, series_pattern(other)) for f in mine) \
                or any(fnmatch.fnmatch(f, series_pattern(name)) for f in theirs):
            return (f"{name!r} is not allowed: its files would collide with those of the analysis {other!r} "
                    f"({other}_0001.vtu, {other}.ckpt.json, ...); choose another name")
    return None


# -- running -------------------------------------------------------------------------------
def _mesh_info(spec):
    m = spec.mesh
    info = {"nodes": m.n_nodes, "cells": m.n_cells, "cell_type": m.cell_type, "pattern": m.pattern,
            "source": spec.geometry.get("file") or spec.geometry["type"]}
    if len(m.slit_pairs):
        info["slit_pairs"] = m.slit_pairs.tolist()
        info["note"] = (f"{len(m.slit_pairs)} pair(s) of coincident nodes on the boundary, not joined by a cell: "
                        "a slit or crack, the plate is cut there (merge them in the mesh to join it)")
    return info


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


def _write(out: Path, a, doc, csv_text, mesh_writer) -> list[str]:
    from ..io import write_json, write_text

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


def selected(a, point: dict, cell: dict) -> tuple[dict, dict]:
    """The arrays of a state file that the block's ``output_fields`` keeps (``displacement``
    always; all of them without the key)."""
    keep = getattr(a, "output_fields", None)
    if keep is None:
        return point, cell
    return ({k: v for k, v in point.items() if k == "displacement" or k in keep},
            {k: v for k, v in cell.items() if k in keep})


def selected_fields(a, fields):
    """A ``write_series`` fields callback restricted to the block's ``output_fields``."""
    if fields is None:
        return None
    return lambda k: selected(a, *fields(k))


def reaction_files(out, a, rows, x: str = "load_factor") -> list[str]:
    """``<name>_reactions.csv`` (with csv output): one row per state (its step and ``x``: the load
    factor, or the time t) and node set."""
    from ..io import write_text

    if "csv" not in a.output:
        return []
    header = ["step", x, "node_set", "Fx", "Fy", "Fz", "Mx", "My", "Mz", "cx", "cy", "cz"]
    p = write_text(out / f"{a.name}_reactions.csv", _csv(rows, header))
    return [str(p.relative_to(out))]


def reaction_rows(step, lam, resultants) -> list[tuple]:
    return [(step, float(lam), name, *map(float, r.force), *map(float, r.moment), *map(float, r.centre))
            for name, r in resultants.items()]


def reaction_lines(resultants) -> list[str]:
    return [f"  reaction on {name}: F = ({', '.join(f'{v:.4g}' for v in r.force)}) N, "
            f"M = ({', '.join(f'{v:.4g}' for v in r.moment)}) N m about ({', '.join(f'{v:.4g}' for v in r.centre)})"
            for name, r in resultants.items() if name != "all"]


def _record_block(folder, a, files) -> None:
    """Note the block's files as flexplate's; drop the steps of an earlier, longer series."""
    folder.record(files)
    for pattern in series_patterns(a.name):
        folder.remove_stale(pattern, files)
