"""Figures 4 and 5 of the paper and the convergence plot (flexplate.paper.figures)."""

import json

import numpy as np
import pytest

pytest.importorskip("matplotlib")

import matplotlib.image as mpimg  # noqa: E402

from flexplate.analysis.modal import ModalSettings, modal  # noqa: E402
from flexplate.material import Material, Section  # noqa: E402
from flexplate.mesh import rectangle_triangles  # noqa: E402
from flexplate.model import Model  # noqa: E402
from flexplate.paper import table_column  # noqa: E402
from flexplate.paper.convergence import convergence_data, convergence_figure, relative_errors  # noqa: E402
from flexplate.paper.figures import (  # noqa: E402
    PAPER_IGUCHI_20x20,
    boundary_crossings,
    chladni_figure,
    iguchi_family,
    inplane_figure,
    nodal_lines,
    panel_boxes,
    transverse_modes,
    write_figures,
)
from flexplate.paper.normalization import Omega  # noqa: E402


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """write_figures once (Fig. 4 and 5 at the paper's meshes, a small convergence study)."""
    import flexplate.paper.figures as F

    out = tmp_path_factory.mktemp("figs")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(F, "convergence_data", lambda **kw: convergence_data(meshes=(2, 4), bcs=("SSSS",)))
        paths = write_figures(out, quick=True)
    return out, paths, json.loads(paths["json"].read_text())


@pytest.fixture(scope="module")
def out(written):
    return written[0]


@pytest.fixture(scope="module")
def fig4(written):
    _, paths, meta = written
    return paths["fig4"], meta["fig4_Omega"]


@pytest.fixture(scope="module")
def fig5(out):
    path = out / "fig5_direct.png"
    return path, inplane_figure(path)


@pytest.fixture(scope="module")
def modes20():
    return transverse_modes(20, 32)


def _dark(img):
    rgb = img[..., :3] if img.ndim == 3 else img[..., None]
    return rgb.mean(axis=-1) < 0.5


def _panels(img, n, ncols, inset=4):
    H, W = img.shape[:2]
    for x0, y0, x1, y1 in panel_boxes(n, ncols):
        r0, r1 = int(round((1 - y1) * H)) + inset, int(round((1 - y0) * H)) - inset
        c0, c1 = int(round(x0 * W)) + inset, int(round(x1 * W)) - inset
        yield img[r0:r1, c0:c1]


def _check_png(path, n, ncols, band):
    img = mpimg.imread(str(path))
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 400
    frac = _dark(img).mean()
    assert band[0] < frac < band[1], frac
    for k, p in enumerate(_panels(img, n, ncols)):
        d = _dark(p)
        assert p[..., :3].var() > 1e-4, f"panel {k} is blank"
        assert 0.002 < d.mean() < 0.5, (k, d.mean())


# -- Fig. 4 ------------------------------------------------------------------
@pytest.mark.slow
def test_fig4_png_not_blank(fig4):
    path, om = fig4
    assert path.stat().st_size > 10_000
    _check_png(path, len(om), 8, (0.005, 0.25))


def test_fig4_omega_are_the_modal_run(modes20):
    # the brief's model, solved independently of flexplate.paper.figures
    model = Model(rectangle_triangles(20, pattern="diamond"), "dkt-spacar",
                  Section(Material(1.0, 0.3, 1.0), 0.01), "FFFF", "transverse")
    res = modal(model, ModalSettings(n_modes=32, kind="transverse"))
    assert res.rigid_modes == 3
    om = modes20.Omega
    np.testing.assert_allclose(om, Omega(model, res), rtol=1e-10)
    assert len(om) == 32 and np.all(np.diff(om) >= -1e-12)
    assert abs(om[0] - 1.3646) < 5e-5


def test_fig4_labels(fig4, modes20):
    _, om = fig4
    np.testing.assert_allclose(om, modes20.Omega, rtol=1e-12)


def test_chladni_figure_returns_the_panels_omega(tmp_path):
    path = tmp_path / "small.png"
    om = chladni_figure(path, n=8, n_modes=8, ncols=4)
    model = Model(rectangle_triangles(8, pattern="diamond"), "dkt-spacar",
                  Section(Material(1.0, 0.3, 1.0), 0.01), "FFFF", "transverse")
    res = modal(model, ModalSettings(n_modes=8, kind="transverse"))
    np.testing.assert_allclose(om, Omega(model, res), rtol=1e-10)
    _check_png(path, 8, 4, (0.005, 0.3))


def test_fig4_iguchi_family_matches_paper(fig4, modes20):
    """Sec. 4: symmetric about the mid-lines, antisymmetric about the diagonals."""
    _, om = fig4
    fam = [om[k] for k in iguchi_family(modes20)]
    assert len(fam) == len(PAPER_IGUCHI_20x20)
    for ours, printed in zip(fam, PAPER_IGUCHI_20x20):
        assert abs(ours - printed) <= 0.5e-5, (ours, printed)
    # and each quoted value is among the 32 labels
    for printed in PAPER_IGUCHI_20x20:
        assert min(abs(np.asarray(om) - printed)) <= 0.5e-5


def test_degenerate_pairs_are_mirror_pure(modes20):
    om = modes20.Omega
    for k in range(len(om) - 1):
        if abs(om[k + 1] - om[k]) <= 1e-6 * om[k]:
            a, b = modes20.parity[k], modes20.parity[k + 1]
            assert (a["x"], b["x"]) == (1, -1) and a["y"] == -b["y"] != 0


def test_fig4_deterministic(modes20):
    again = transverse_modes(20, 32)
    for f, g in zip(modes20.fields, again.fields):
        np.testing.assert_allclose(f, g, atol=1e-9 * np.abs(f).max())


def test_nodal_lines_end_on_the_boundary(modes20):
    mesh = modes20.model.mesh
    for k, f in enumerate(modes20.fields):
        lines = nodal_lines(mesh, f, subdiv=2)
        assert lines, f"mode {k} has no nodal line"
        on, inside = boundary_crossings(lines, mesh.size)
        assert inside == 0, f"mode {k}: a nodal line ends inside the plate"
        assert on % 2 == 0, f"mode {k}: odd number of boundary crossings ({on})"
        # the sign of w changes an even number of times around the boundary
        w = f[:, 0]
        loop = np.concatenate([mesh.node_set("y0"), mesh.node_set("x1"),
                               mesh.node_set("y1")[::-1], mesh.node_set("x0")[::-1]])
        s = np.sign(w[loop])
        s = s[s != 0]
        assert np.count_nonzero(s != np.roll(s, 1)) % 2 == 0


def test_nodal_lines_are_smooth(modes20):
    """No kinks: consecutive segments turn by less than 15 degrees (modes whose lines do not cross)."""
    mesh = modes20.model.mesh
    for k in (2, 5, 18, 19):  # closed curves and wavy edge-to-edge lines, no crossing
        for pts, _closed in nodal_lines(mesh, modes20.fields[k], subdiv=3):
            d = np.diff(pts, axis=0)
            d = d[np.linalg.norm(d, axis=1) > 1e-9]
            t = d / np.linalg.norm(d, axis=1)[:, None]
            cos = np.sum(t[1:] * t[:-1], axis=1)
            assert cos.min() > np.cos(np.radians(15)), (k, cos.min())


# -- Fig. 5 ------------------------------------------------------------------
@pytest.mark.slow
def test_fig5_png_not_blank(fig5):
    path, om = fig5
    _check_png(path, len(om), 5, (0.01, 0.35))


def test_fig5_omega_are_table9_16x16(fig5):
    _, om = fig5
    printed = table_column(9, 4)
    assert len(om) == 10
    for ours, p in zip(om, printed):
        assert abs(ours - p) <= 0.5e-4 * (1 + 1e-9), (ours, p)
        assert f"{ours:.4f}" == f"{p:.4f}"


# -- convergence -------------------------------------------------------------
def test_convergence(out):
    data = convergence_data(meshes=(2, 4, 8))
    assert set(data) == {"FFFF", "SSSS", "CCCC"}
    np.testing.assert_allclose(data["SSSS"]["reference"][:4], [2, 5, 5, 8], rtol=1e-9)
    rows = data["FFFF"]["dkt-spacar"]
    assert [d for d, _ in rows] == [27, 75, 243]
    for bc in data:
        dofs, mean, first = relative_errors(data[bc]["dkt-spacar"], data[bc]["reference"])
        assert np.all(np.isfinite(mean)) and mean[-1] < mean[0] and first[-1] < 0.05
    path = out / "conv.png"
    convergence_figure(path, data)
    img = mpimg.imread(str(path))
    assert 0.005 < _dark(img).mean() < 0.3


def test_convergence_skips_missing_elements():
    data = convergence_data(elements=("dkt-spacar", "no-such-element"), meshes=(2,), bcs=("SSSS",))
    assert set(data["SSSS"]) == {"reference", "dkt-spacar"}


def test_write_figures(written):
    out, paths, meta = written
    for key in ("fig4", "fig5", "convergence_SSSS", "json"):  # the study of this fixture: SSSS only
        assert paths[key].exists() and paths[key].stat().st_size > 0
        assert paths[key].parent == out
    assert paths["fig4"].name == "fig4_chladni.png" and paths["fig5"].name == "fig5_inplane.png"
    assert paths["convergence_SSSS"].name == "convergence_SSSS.png"
    assert len(meta["fig4_Omega"]) == 32 and len(meta["fig5_Omega"]) == 10
    np.testing.assert_allclose(meta["fig4_iguchi"], PAPER_IGUCHI_20x20, atol=0.5e-5)
    _check_png(paths["fig5"], 10, 5, (0.01, 0.35))
    assert not list(out.glob(".*.tmp"))
