import numpy as np
import pytest

from flexplate.material import Material, Section


@pytest.fixture
def section():
    return Section(Material(E=1.0, nu=0.3, rho=1.0), thickness=0.01)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def assert_force_and_tangent_match_energy(el, q, rtol_force=1e-7, rtol_tangent=1e-6):
    """Force = central differences of the energy, tangent = central differences of the
    force, for a one-cell element at coordinates q."""
    f, K = el.force_and_tangent(q)
    n = len(q)
    h = 1e-6
    fd = np.zeros(n)
    Kfd = np.zeros((n, n))
    for i in range(n):
        d = np.zeros(n)
        d[i] = h
        fd[i] = (el.strain_energy(q + d) - el.strain_energy(q - d))[0] / (2 * h)
        Kfd[:, i] = (el.internal_force(q + d) - el.internal_force(q - d))[0] / (2 * h)
    assert np.abs(fd - f[0]).max() < rtol_force * np.abs(f).max()
    assert np.abs(Kfd - K[0]).max() < rtol_tangent * np.abs(K).max()
    np.testing.assert_allclose(K[0], K[0].T, atol=1e-14 * np.abs(K).max())


def model_file_error(tmp_path, capsys, text, name="bad.toml"):
    """Run a model file that must fail: exit code 2, one line on stderr, nothing written.
    Returns the message."""
    from flexplate.cli import main

    f = tmp_path / name
    f.write_text(text)
    assert main(["run", str(f), "--out", str(tmp_path / "never"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("flexplate: error: "), err
    never = tmp_path / "never"
    if never.exists():  # found when it ran: only the summary saying so (and flexplate's manifest)
        import json

        assert {p.name for p in never.iterdir()} <= {"summary.json", ".flexplate-manifest.json"}
        assert json.loads((never / "summary.json").read_text())["status"] == "failed"
    return err.strip()
