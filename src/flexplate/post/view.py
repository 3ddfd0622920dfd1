"""``flexplate view``: a mode shape or a deformed state of a result file as a PNG.

For users without ParaView: a 3-D surface (``plot_trisurf`` on the deformed
mesh, quadrilaterals split into two triangles), coloured by the displacement
along the plate normal (or by its magnitude when the motion is mostly in
plane). Reads the ``.vtu`` (or ``.xdmf``) files that ``flexplate run``
writes: arrays ``mode_K`` (modal, buckling) or ``displacement`` (static
states). The title takes the frequency or load factor from the result's JSON
beside it when there is one. ``--field NAME[:K]`` colours it by any point or cell array
of the file instead (the stress resultants, ``von_mises_top``, ...).
"""

from __future__ import annotations

import io
import json
import re
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import write_text
from .vtk import read_result


def _arrays(m):
    modes = sorted((int(k.split("_")[1]), k) for k in m.point_data if re.fullmatch(r"mode_\d+", k))
    return modes, "displacement" in m.point_data


def _triangles(m):
    tris = []
    for b in m.cells:
        d = np.asarray(b.data)
        if b.type == "triangle":
            tris.append(d)
        elif b.type == "quad":
            tris += [d[:, [0, 1, 2]], d[:, [0, 2, 3]]]
    if not tris:
        raise InputError("the result file holds no triangle or quad cells")
    return np.concatenate(tris)


def _title(path: Path, key: str, k: int | None) -> str:
    side = path.with_suffix(".json")
    extra = ""
    if side.is_file():
        try:
            doc = json.loads(side.read_text())
        except (OSError, ValueError):
            doc = {}
        if k is not None and isinstance(doc.get("modes"), list) and 0 < k <= len(doc["modes"]):
            mode = doc["modes"][k - 1]
            if "f" in mode:
                extra = f", f = {mode['f']:.6g} Hz"
            elif "load_factor" in mode:
                extra = f", load factor {mode['load_factor']:.6g}"
    return f"{path.name}: {key}{extra}"


def _cell_triangles(m) -> np.ndarray:
    """For each triangle of :func:`_triangles`, the index of its cell over all cell blocks."""
    out, start = [], 0
    for b in m.cells:
        n = len(b.data)
        if b.type == "triangle":
            out.append(start + np.arange(n))
        elif b.type == "quad":
            out += [start + np.arange(n)] * 2
        start += n
    return np.concatenate(out)


def _field_values(m, field: str, tri) -> tuple[np.ndarray, str]:
    """One value per triangle of the array ``field`` (``NAME`` or ``NAME:K``, the K-th component
    from 0; a vector without K: its magnitude), from point data (averaged over the corners) or
    cell data."""
    name, _, comp = field.partition(":")
    if name in m.point_data:
        raw = np.asarray(m.point_data[name], float)
    elif name in m.cell_data:
        raw = np.concatenate([np.asarray(a, float) for a in m.cell_data[name]])
    else:
        have = sorted(set(m.point_data) | set(m.cell_data))
        raise InputError(f"--field {field!r}: the result has no array {name!r}; it has {', '.join(have)}")
    if raw.ndim > 1 and raw.shape[1] > 1:
        if comp:
            if not comp.isdigit() or int(comp) >= raw.shape[1]:
                raise InputError(f"--field {field!r}: component {comp!r} is not allowed; allowed: 0..{raw.shape[1] - 1}")
            raw, label = raw[:, int(comp)], f"{name}[{comp}]"
        else:
            raw, label = np.linalg.norm(raw, axis=1), f"|{name}|"
    else:
        raw, label = raw.reshape(len(raw)), name
    if not np.all(np.isfinite(raw)):
        raise InputError(f"--field {field!r} holds NaN or infinite values")
    per_tri = raw[tri].mean(axis=1) if name in m.point_data else raw[_cell_triangles(m)]
    return per_tri, label


def equal_axes(ax, lo, hi) -> None:
    """A 3-D axes box of equal sides around the bounds ``lo``, ``hi`` (3,) [m], so that a plate
    is not distorted, with the axes named."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    mid, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1e-300)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")


def render(result, mode: int | None = None, out=None, dpi: int = 120, field: str | None = None) -> Path:
    """Render ``mode`` (1-based; default: the displacement, else mode 1) of ``result`` to a PNG,
    coloured by the normal displacement or by the array ``field`` (``NAME[:K]``, e.g.
    ``von_mises_top`` or ``bending_moment:0``; point or cell data).

    Returns the PNG path (default: beside the result, ``<stem>-mode<K>.png``
    or ``<stem>.png``; with ``field``, ``<stem>-<NAME>.png``).
    """
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)

    path = Path(result)
    m = read_result(path)
    modes, has_disp = _arrays(m)
    if mode is not None:
        if isinstance(mode, bool) or not isinstance(mode, int) or mode < 1:
            raise InputError(f"--mode {mode!r} is not allowed; allowed: an integer >= 1")
        names = dict(modes)
        if mode not in names:
            have = f"modes 1..{modes[-1][0]}" if modes else "no mode shapes (a state: leave out --mode)"
            raise InputError(f"{path.name} has no mode {mode}; it has {have}")
        key = names[mode]
    elif has_disp:
        key = "displacement"
    elif modes:
        key, mode = modes[0][1], modes[0][0]
    else:
        raise InputError(f"{path.name} has neither mode shapes (mode_K) nor a displacement; not a flexplate result")
    P = np.asarray(m.points, float)
    if P.shape[1] == 2:
        P = np.column_stack([P, np.zeros(len(P))])
    u = np.asarray(m.point_data[key], float)
    if u.ndim != 2 or u.shape != (len(P), 3):
        raise InputError(f"{path.name}: array {key!r} is not a displacement field (shape {u.shape})")
    if not np.all(np.isfinite(u)):
        raise InputError(f"{path.name}: array {key!r} holds NaN or infinite values")
    size = float(np.ptp(P, axis=0).max()) or 1.0
    umax = float(np.linalg.norm(u, axis=1).max())
    if mode is not None or umax < 0.02 * size:  # modes and tiny states magnified; large states true to scale
        scale = 0.15 * size / umax if umax > 0 else 1.0
    else:
        scale = 1.0
    c = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - c, full_matrices=False)
    normal = vt[2]
    un = u @ normal
    if np.sum(un**2) >= 0.5 * np.sum(u**2):
        value, label = un, "normal displacement"
    else:
        value, label = np.linalg.norm(u, axis=1), "|displacement|"
    D = P + scale * u
    tri = _triangles(m)
    fig = Figure(figsize=(7, 5.5))
    ax = fig.add_subplot(projection="3d")
    surf = ax.plot_trisurf(D[:, 0], D[:, 1], D[:, 2], triangles=tri, cmap="coolwarm", linewidth=0.1,
                           edgecolor=(0, 0, 0, 0.25), antialiased=True)
    if field is None:
        colour = value[tri].mean(axis=1)
        lim = np.abs(value).max() or 1.0
        clim = (-lim if label.startswith("normal") else 0.0, lim)
    else:
        colour, label = _field_values(m, field, tri)
        lo_c, hi_c = float(colour.min()), float(colour.max())
        clim = (lo_c, hi_c if hi_c > lo_c else lo_c + 1.0)
        surf.set_cmap("viridis" if lo_c >= 0 else "coolwarm")
    surf.set_array(colour)
    surf.set_clim(*clim)
    fig.colorbar(surf, ax=ax, shrink=0.6, label=label)
    equal_axes(ax, D.min(0), D.max(0))
    ax.set_title(_title(path, key, mode) + (f"  (x{scale:.3g})" if scale != 1.0 else "")
                 + (f", coloured by {label}" if field else ""), fontsize=9)
    beside = out is None
    if beside:
        from ..outdir import claim_beside

        stem = f"{path.stem}-mode{mode}" if key != "displacement" else path.stem
        out = claim_beside(path.with_name(f"{stem}-{field.partition(':')[0]}.png" if field else f"{stem}.png"))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    written = write_text(out, buf.getvalue())
    if beside:
        from ..outdir import record_beside

        record_beside(written)
    return written
