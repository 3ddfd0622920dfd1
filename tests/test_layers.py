"""The layers of the package: the paper's reproduction consumes the core, never the other way round."""

import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

RUN_A_MODEL = """
import sys
from pathlib import Path

import numpy as np
import tempfile
from flexplate import modelfile
text = (Path({examples!r}) / "square_ssss_modal.toml").read_text().replace("nx = 16\\nny = 16", "nx = 4\\nny = 4")
spec = modelfile.load_text(text, "m.toml")
with tempfile.TemporaryDirectory() as tmp:
    modelfile.run(spec, tmp, quiet=True, echo=lambda s: None)
import flexplate.analysis, flexplate.multibody, flexplate.model
print(sorted(k for k in sys.modules if k.startswith("flexplate.paper")))
"""


def test_running_a_model_file_does_not_load_the_paper():
    out = subprocess.run([sys.executable, "-c", RUN_A_MODEL.format(examples=str(ROOT / "examples"))],
                         capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_the_core_never_imports_the_paper():
    core = [p for p in (ROOT / "src" / "flexplate").rglob("*.py")
            if not {"paper", "post"} & set(p.relative_to(ROOT / "src" / "flexplate").parts[:-1])
            and p.relative_to(ROOT / "src" / "flexplate").as_posix() != "cli/paper.py"]
    offenders = [str(p.relative_to(ROOT)) for p in core
                 if "from .paper" in p.read_text() or "from ..paper" in p.read_text()
                 or "flexplate.paper" in p.read_text()]
    assert len(core) > 30 and offenders == []


def test_modules_are_small():
    """No module in src/ exceeds 600 lines (split along its concerns)."""
    mods = sorted((ROOT / "src" / "flexplate").rglob("*.py"))
    big = {str(p.relative_to(ROOT)): n for p in mods if (n := len(p.read_text().splitlines())) > 600}
    assert len(mods) > 60 and big == {}, big
    assert len(list((ROOT / "src" / "flexplate" / "modelfile").rglob("*.py"))) >= 10


FEATURES = ("rotation_dofs", "frames", "frames0", "node_axes", "slots", "moment_on", "drilling_strains", "edge_trace")


def test_element_features_are_declared_not_probed():
    import re

    from flexplate.elements.base import NodeRotations, element_class

    probe = re.compile(r"(?:getattr|hasattr)\([^)]*[\"'](" + "|".join(FEATURES) + r")[\"']")
    outside = [p for p in (ROOT / "src" / "flexplate").rglob("*.py") if "elements" not in p.parts]
    hits = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in outside for m in probe.finditer(p.read_text())]
    assert len(outside) > 40 and hits == []
    # the protocol answers for the class and for an instance alike
    assert [isinstance(element_class(n), NodeRotations) for n in ("dkt-spacar", "dkt-batoz", "ancf-tp", "ancf-fp")] \
        == [True, True, False, False]


def test_every_factorization_goes_through_the_solvers():
    """No analysis calls SciPy's factorizations itself: flexplate.solvers (factorize, factorize_lu,
    factorize_kkt) chooses the backend and reports a singular matrix in one way."""
    import re

    call = re.compile(r"\b(splu|spsolve|factorized|lu_factor)\(")
    outside = [p for p in (ROOT / "src" / "flexplate").rglob("*.py")
               if "solvers" not in p.parts and "paper" not in p.parts]
    hits = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in outside for m in call.finditer(p.read_text())]
    assert len(outside) > 40 and hits == []


def test_the_kkt_factorization_solves_a_saddle_point():
    import scipy.sparse as sp

    from flexplate.solvers import factorize_kkt

    rng = np.random.default_rng(1)
    A = rng.standard_normal((6, 6))
    S = sp.csr_matrix(A @ A.T + 6 * np.eye(6))
    G = sp.csr_matrix(rng.standard_normal((2, 6)))
    b, c = rng.standard_normal(6), rng.standard_normal(2)
    x, y = factorize_kkt(S, G)(b, c)
    np.testing.assert_allclose(S @ x + G.T @ y, b, atol=1e-12)
    np.testing.assert_allclose(G @ x, c, atol=1e-12)
    # the closed form through the Schur complement
    Si = np.linalg.inv(S.toarray())
    y_ref = np.linalg.solve(G.toarray() @ Si @ G.toarray().T, G.toarray() @ Si @ b - c)
    np.testing.assert_allclose(y, y_ref, rtol=1e-10)


def test_the_system_layer_does_not_import_the_analyses():
    """flexplate.system (PlateSystem) and flexplate.multibody sit below flexplate.analysis."""
    code = ("import sys, flexplate.system, flexplate.multibody; "
            "print(sorted(k for k in sys.modules if k.startswith('flexplate.analysis')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_errors_are_routed_by_type_not_by_their_text():
    """The model-file layer tells an element/mesh mismatch from a support error by the exception's
    type (ElementMeshError), never by matching words of its message."""
    import re

    import pytest

    from flexplate.errors import ElementMeshError, InputError
    from flexplate.material import Material, Section
    from flexplate.mesh import rectangle_triangles
    from flexplate.model import Model

    routed = re.compile(r"\"[^\"]*\" in str\(exc\)")
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "src" / "flexplate").rglob("*.py")
                 if routed.search(p.read_text())]
    assert offenders == []
    with pytest.raises(ElementMeshError, match="needs a quad mesh") as exc:
        Model(rectangle_triangles(2, 2), "ancf-tp", Section(Material(1.0, 0.3, 1.0), 0.01), "CFFF")
    assert isinstance(exc.value, InputError)


def test_plate_and_constrained_statics_share_one_newton():
    """analysis.newton drives both: the plate's problem and the constrained system's are
    ``system.Problem``s, and neither statics module has Newton loops of its own."""
    from flexplate.analysis import constrained, newton, nonlinear
    from flexplate.material import Material, Section
    from flexplate.mesh import rectangle_quads
    from flexplate.model import Model
    from flexplate.multibody import Multibody
    from flexplate.system import Problem

    model = Model(rectangle_quads(2, 1), "ancf-tp", Section(Material(1.0, 0.3, 1.0), 0.01), "CFFF", "full")
    assert isinstance(nonlinear._Problem(model, [], "auto"), Problem)
    assert isinstance(constrained._ConstrainedProblem(Multibody(model)), Problem)
    for mod in (nonlinear, constrained):
        assert not hasattr(mod, "_newton") or mod._newton is newton._newton
    assert nonlinear._load_control is newton._load_control is constrained._load_control


def test_library_code_logs_instead_of_printing():
    """print() only in the command line (flexplate/cli/): the library says what it did through
    the 'flexplate' logger (model files' result lines, the reproduction's summary) unless the
    caller passes an ``echo``."""
    import logging
    import re

    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "src" / "flexplate").rglob("*.py")
                 if "cli" not in p.relative_to(ROOT / "src" / "flexplate").parts[:-1]
                 and re.search(r"(?<![\w.])print\(", p.read_text())]
    assert offenders == []
    from flexplate import modelfile

    text = (ROOT / "examples" / "square_ssss_modal.toml").read_text().replace("nx = 16\nny = 16", "nx = 2\nny = 2")
    spec = modelfile.load_text(text, "m.toml")
    records = []
    handler = logging.Handler()
    handler.emit = records.append
    log = logging.getLogger("flexplate")
    log.addHandler(handler)
    old = log.level
    log.setLevel(logging.INFO)
    try:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            modelfile.run(spec, tmp, quiet=True)
    finally:
        log.removeHandler(handler)
        log.setLevel(old)
    assert any("f = " in r.getMessage() for r in records)


def test_the_paper_normalization_lives_in_the_paper():
    """The core gives rad/s and the section's frequency scales; Omega is the paper's
    (``flexplate.paper.normalization``), checked against the closed form of the SSSS square."""
    import dataclasses

    from flexplate.analysis.modal import ModalResult, ModalSettings, modal
    from flexplate.material import Material, Section
    from flexplate.mesh import rectangle_triangles
    from flexplate.model import Model
    from flexplate.paper.normalization import Omega, omega0

    assert "Omega" not in {f.name for f in dataclasses.fields(ModalResult)}
    assert not any(hasattr(Model, k) for k in ("omega_transverse", "omega_inplane", "n_dofs_paper"))
    sec = Section(Material(2.0e11, 0.3, 7800.0), 0.02)
    model = Model(rectangle_triangles(16, 16, 2.0, 2.0, pattern="diamond"), "dkt-batoz", sec, "SSSS", "transverse")
    D = 2.0e11 * 0.02**3 / (12 * (1 - 0.09))
    assert abs(omega0(model) / (np.pi**2 * np.sqrt(D / (7800.0 * 0.02 * 2.0**4))) - 1) < 1e-14
    res = modal(model, ModalSettings(n_modes=3, kind="transverse"))
    np.testing.assert_allclose(Omega(model, res), [2.0, 5.0, 5.0], rtol=1e-2)  # Navier: m^2 + n^2
