"""``flexplate view SERIES.pvd``: a series of states (a dynamic run, a nonlinear path) as an
animated GIF or MP4, through matplotlib's animation writers.

Every frame is the deformed plate of one step of the collection, drawn as in
:func:`flexplate.post.view.render`: coloured by the displacement along the plate's normal (or
by ``--field NAME[:K]``), with one scale, one set of axis limits and one colour range for the
whole series, so that the frames compare. The title carries the step's timestep (time or load
factor). GIF needs only Pillow (a matplotlib dependency); MP4 needs ``ffmpeg`` on the PATH.
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import check_readable, write_text
from .view import _field_values, _triangles, equal_axes
from .vtk import read_result

#: the animation formats, by the output file's suffix
WRITERS = {".gif": "pillow", ".mp4": "ffmpeg"}


def read_collection(path) -> list[tuple[float, Path]]:
    """The ``(timestep, file)`` entries of a ParaView ``.pvd`` collection, files relative to it."""
    path = check_readable(path, "series")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise InputError(f"series {str(path)!r} is not a ParaView collection (XML: {exc})") from None
    entries = []
    for ds in root.iter("DataSet"):
        name, t = ds.get("file"), ds.get("timestep", "0")
        try:
            step = float(t)
        except ValueError:
            raise InputError(f"series {str(path)!r}: timestep {t!r} is not a number") from None
        if not name:
            raise InputError(f"series {str(path)!r}: a DataSet without a file")
        entries.append((step, path.parent / name))
    if not entries:
        raise InputError(f"series {str(path)!r} holds no DataSet; allowed: a .pvd written by flexplate run")
    return entries


def _frames(entries, field):
    """Per step: the reference points, the displacement and the colour per triangle."""
    frames, tri = [], None
    for t, f in entries:
        m = read_result(f)
        if "displacement" not in m.point_data:
            raise InputError(f"{f.name} has no displacement array; not a flexplate state")
        P = np.asarray(m.points, float)
        if P.shape[1] == 2:
            P = np.column_stack([P, np.zeros(len(P))])
        u = np.asarray(m.point_data["displacement"], float)
        if u.shape != (len(P), 3) or not np.all(np.isfinite(u)):
            raise InputError(f"{f.name}: its displacement is not a finite (n_points, 3) array")
        if tri is None:
            try:
                tri = _triangles(m)
            except InputError as exc:
                raise InputError(f"{f.name}: {exc} (a rigid bodies' series?); allowed: a plate's series") from None
        if field is None:
            colour, label = None, None
        else:
            colour, label = _field_values(m, field, tri)
        frames.append((t, P, u, colour, label))
    return frames, tri


def animate(series, out=None, field: str | None = None, fps: float = 10.0, dpi: int = 100) -> Path:
    """Render every step of the collection ``series`` (a ``.pvd``) into ``out`` (``.gif`` or
    ``.mp4``; default ``<stem>.gif`` beside it, ``<stem>-<NAME>.gif`` with ``field``).

    Returns the file written (atomically; a device or pipe is written through). The default
    output beside the series is refused when a file of its name exists that flexplate did not
    write (``outdir.claim_beside``); an ``out`` given is the caller's choice.
    """
    import matplotlib.animation as animation
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)

    series = Path(series)
    beside = out is None
    if beside:
        from ..outdir import claim_beside

        # before the rendering: a file of that name flexplate did not write stays
        out = claim_beside(series.with_name(f"{series.stem}-{field.partition(':')[0]}.gif" if field
                                            else f"{series.stem}.gif"))
    out = Path(out)
    writer_name = WRITERS.get(out.suffix.lower())
    if writer_name is None:
        raise InputError(f"--out {str(out)!r}: allowed: a .gif or .mp4 file for a series")
    if not isinstance(fps, (int, float)) or not np.isfinite(fps) or not 0 < fps <= 120:
        raise InputError(f"--fps {fps!r} is not allowed; allowed: a number in (0, 120]")
    if not animation.writers.is_available(writer_name):
        raise InputError(f"--out {str(out)!r}: MP4 needs ffmpeg on the PATH (matplotlib's FFMpegWriter), which "
                         "this machine lacks; allowed: a .gif")
    frames, tri = _frames(read_collection(series), field)
    P = frames[0][1]
    size = float(np.ptp(P, axis=0).max()) or 1.0
    umax = max(float(np.linalg.norm(u, axis=1).max()) for _, _, u, _, _ in frames)
    scale = 0.15 * size / umax if 0 < umax < 0.02 * size else 1.0  # small motions magnified, as in view
    c = P.mean(axis=0)
    normal = np.linalg.svd(P - c, full_matrices=False)[2][2]
    if field is None:
        colours = [(u @ normal)[tri].mean(axis=1) for _, _, u, _, _ in frames]
        label = "normal displacement"
    else:
        colours, label = [fr[3] for fr in frames], frames[0][4]
    lo_c, hi_c = min(float(x.min()) for x in colours), max(float(x.max()) for x in colours)
    if field is None:
        lim = max(abs(lo_c), abs(hi_c)) or 1.0
        lo_c, hi_c = -lim, lim
    hi_c = hi_c if hi_c > lo_c else lo_c + 1.0
    D = [P + scale * u for _, _, u, _, _ in frames]
    lo, hi = np.min([d.min(0) for d in D], axis=0), np.max([d.max(0) for d in D], axis=0)
    fig = Figure(figsize=(7, 5.5))
    ax = fig.add_subplot(projection="3d")
    cmap = "viridis" if field is not None and lo_c >= 0 else "coolwarm"

    def draw(k):
        ax.clear()
        d = D[k]
        surf = ax.plot_trisurf(d[:, 0], d[:, 1], d[:, 2], triangles=tri, cmap=cmap, linewidth=0.1,
                               edgecolor=(0, 0, 0, 0.25))
        surf.set_array(colours[k])
        surf.set_clim(lo_c, hi_c)
        equal_axes(ax, lo, hi)
        ax.set_title(f"{series.name}: step {k}, timestep {frames[k][0]:.6g}" + (f"  (x{scale:.3g})" if scale != 1.0 else "")
                     + f", {label}", fontsize=9)
        return surf

    first = draw(0)
    fig.colorbar(first, ax=ax, shrink=0.6, label=label)
    anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    writer = animation.writers[writer_name](fps=fps)  # type: ignore[arg-type]  # (a float works: a rate)
    with tempfile.TemporaryDirectory(prefix=".flexplate-anim.") as tmp:
        tmp_file = Path(tmp) / f"frames{out.suffix.lower()}"
        anim.save(str(tmp_file), writer=writer, dpi=dpi)
        written = write_text(out, tmp_file.read_bytes())
    if beside:
        from ..outdir import record_beside

        record_beside(written)
    return written
