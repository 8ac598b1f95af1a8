"""The committed stub bipedmc/__init__.pyi is the generator's output (regenerate with
`PYTHONPATH=build/python python3 -m bipedmc._stub > src/python/bipedmc/__init__.pyi`)."""
import pathlib

import bipedmc
from bipedmc import _stub
from conftest import SOURCE


def test_stub_is_up_to_date():
    committed = (SOURCE / "src" / "python" / "bipedmc" / "__init__.pyi").read_text()
    assert committed == _stub.stub(), "regenerate src/python/bipedmc/__init__.pyi (see this test's docstring)"


def test_stub_names_every_public_function():
    text = _stub.stub()
    for name in bipedmc.__all__:
        assert f"def {name}(" in text or f"class {name}" in text or f"{name}:" in text, name
