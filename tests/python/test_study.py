"""Study: from a file, a TOML string and a dict with the same keys; fields with units; the
CLI's one-line messages as ValueError."""
import tomllib

import numpy as np
import pytest

import bipedmc
from conftest import SOURCE, paper_text


def test_file_string_and_dict_give_the_same_study(paper_file):
    text = paper_text()
    a = bipedmc.Study(paper_file)
    b = bipedmc.Study.from_toml(text)
    c = bipedmc.Study(tomllib.loads(text))
    assert a.differences(b) == [] and a.differences(c) == []
    assert a == c
    # The dict study stores the TOML of its settings, which reads back to the same study.
    assert bipedmc.Study.from_toml(c.source_text) == a
    assert a.source_text == text and a.source_path == str(paper_file)


def test_defaults_differ_from_the_paper(paper_file):
    diff = bipedmc.Study().differences(bipedmc.Study(paper_file))
    assert any(d.startswith("perturbation.") for d in diff), diff
    assert bipedmc.Study().differences(bipedmc.Study({})) == []


def test_fields_are_readable_and_writable():
    s = bipedmc.Study(SOURCE / "studies" / "paper.toml")
    assert np.array_equal(s.controller.Lambda, [30.0, 30.0, 30.0])
    s.controller.Lambda = [40, 41, 42.5]
    assert np.array_equal(s.controller.Lambda, [40.0, 41.0, 42.5])
    assert s["controller.Lambda"].tolist() == [40.0, 41.0, 42.5]
    s.reference.x_h.start = 0.3125
    assert s.reference.x_h.start == 0.3125
    s["integrator.stepper"] = "rk4"
    assert s.integrator.stepper == "rk4"
    # The stored text is the new study; it reads back bit for bit.
    assert bipedmc.Study.from_toml(s.source_text) == s
    assert "Lambda = [40.0, 41.0, 42.5]" in s.source_text
    with pytest.raises(AttributeError):
        s.controller.no_such_key = 1


def test_docstrings_carry_units_and_ranges():
    s = bipedmc.Study()
    doc = type(s.controller).Lambda.__doc__
    assert "Unit: 1/s" in doc and "Range:" in doc, doc
    assert "Unit: s" in type(s.reference).duration.__doc__
    # Every key of the schema is a property with a docstring.
    for section, key, type_, unit, doc, range_ in bipedmc._SETTINGS:
        obj = getattr(s, section)
        for part in key.split(".")[:-1]:
            obj = getattr(obj, part)
        prop = getattr(type(obj), key.split(".")[-1])
        assert isinstance(prop, property) and prop.__doc__, f"{section}.{key}"
        if unit:
            assert f"Unit: {unit}." in prop.__doc__


def _cli_message(cli, path):
    p = cli("simulate", path, "--out", str(path) + ".h5", check=False)
    assert p.returncode == 2, p.stderr
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("bipedmc: ")
    return line[len("bipedmc: "):]


@pytest.mark.parametrize(
    "bad",
    [
        "[controller]\nk_min = -1\n",  # range
        "[controller]\nno_such_key = 1\n",  # unknown key
        "[nosuchsection]\nx = 1\n",  # unknown section
        "[integrator]\nstepper = \"euler\"\n",  # not a choice
        "[controller]\nLambda = [1, 2]\n",  # wrong length
    ],
)
def test_bad_studies_raise_the_cli_message(cli, tmp_path, bad):
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    expected = _cli_message(cli, path)
    with pytest.raises(ValueError) as e:
        bipedmc.Study(path)
    assert str(e.value) == expected
    # The same keys as a dict, named "<dict>" instead of the file.
    with pytest.raises(ValueError) as e:
        bipedmc.Study(tomllib.loads(bad))
    assert str(e.value) == expected.replace(str(path), "<dict>")


def test_assignment_is_validated_and_atomic():
    s = bipedmc.Study(SOURCE / "studies" / "paper.toml")
    before = s.to_toml()
    with pytest.raises(ValueError, match=r"studies/paper.toml: key 'controller.k_min': must be"):
        s.controller.k_min = -1.0
    with pytest.raises(ValueError, match=r"key 'integrator.dt_output'"):
        s.integrator.dt_output = 1.0  # longer than the reference
    assert s.to_toml() == before
