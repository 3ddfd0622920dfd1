"""The CLI picks the convergent triangle where the paper's fails the patch test."""

import json

from flexplate.cli import main


def test_default_element_follows_the_mesh_pattern(tmp_path):
    out = tmp_path / "m.json"
    assert main(["modal", "--mesh", "4", "--bc", "CCCC", "--modes", "1", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["element"] == "dkt-batoz"  # nested diamonds
    assert main(["modal", "--mesh", "4", "--bc", "FFFF", "--modes", "1", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["element"] == "dkt-spacar"  # one-way: the paper's element passes
    assert main(["modal", "--mesh", "4", "--bc", "CCCC", "--element", "dkt-spacar", "--modes", "1",
                 "--json", str(out)]) == 0
    assert json.loads(out.read_text())["element"] == "dkt-spacar"
