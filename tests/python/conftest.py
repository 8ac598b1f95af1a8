"""Fixtures of the Python module's tests: the CLI binary (BIPEDMC_BINARY, set by ctest) and
small studies.  Run: ctest -R python_module, or
    PYTHONPATH=build/python BIPEDMC_BINARY=build/bipedmc /usr/bin/python3 -m pytest -q tests/python
"""
import os
import pathlib
import subprocess

import pytest

SOURCE = pathlib.Path(os.environ.get("BIPEDMC_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BINARY = pathlib.Path(os.environ.get("BIPEDMC_BINARY", SOURCE / "build" / "bipedmc"))

# The paper's case (studies/paper.toml) with its [campaign] made small: 16 samples in blocks
# of 8 and a cheap worst-case search (one paper sample costs ~25-40 ms of one core).
SMALL = {
    "samples": "16",
    "block": "8",
    "seed": "7",
    "worst_case_starts": "1",
    "worst_case_evaluations": "4",
}


def paper_text(changes=SMALL) -> str:
    """studies/paper.toml with the values of `changes` in its [campaign] section (text edit)."""
    lines, section = [], ""
    for line in (SOURCE / "studies" / "paper.toml").read_text().splitlines():
        if line.startswith("["):
            section = line.strip()
        key = line.split("=")[0].strip()
        if section == "[campaign]" and key in changes:
            line = f"{key} = {changes[key]}"
        lines.append(line)
    text = "\n".join(lines) + "\n"
    assert all(f"{k} = {v}" in text for k, v in changes.items())
    return text


@pytest.fixture
def cli():
    """Runs the bipedmc binary; returns the CompletedProcess (text)."""

    def run(*args, cwd=None, check=True):
        p = subprocess.run([str(BINARY), *map(str, args)], capture_output=True, text=True, cwd=cwd)
        if check and p.returncode != 0:
            raise AssertionError(f"bipedmc {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
        return p

    return run


@pytest.fixture
def paper_file(tmp_path):
    """The small paper study as a file: tmp/paper_small.toml."""
    p = tmp_path / "paper_small.toml"
    p.write_text(paper_text())
    return p


def _same_value(u, v):
    """Bit for bit: numbers by their bytes, strings (object arrays) by their values."""
    import numpy as np

    u, v = np.asarray(u), np.asarray(v)
    if u.dtype != v.dtype or u.shape != v.shape:
        return False
    if u.dtype.kind == "O":
        return u.tolist() == v.tolist()
    return u.tobytes() == v.tobytes()


def same_h5(a, b, skip=()):
    """Every dataset and attribute of two HDF5 files equal bit for bit (raw bytes), but the
    paths in `skip` ("/metrics/wall_time", "/@wall_time"): returns the list of differences."""
    import h5py
    import numpy as np

    diffs = []

    def attrs(path, x, y):
        for k in sorted(set(x.attrs) | set(y.attrs)):
            if f"{path}@{k}" in skip:
                continue
            if k not in x.attrs or k not in y.attrs:
                diffs.append(f"{path}@{k} missing")
                continue
            if not _same_value(x.attrs[k], y.attrs[k]):
                diffs.append(f"{path}@{k}: {x.attrs[k]!r} != {y.attrs[k]!r}")

    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        names_a, names_b = [], []
        fa.visit(names_a.append)
        fb.visit(names_b.append)
        if sorted(names_a) != sorted(names_b):
            diffs.append(f"objects differ: {sorted(set(names_a) ^ set(names_b))}")
        attrs("/", fa, fb)
        for n in sorted(set(names_a) & set(names_b)):
            x, y = fa[n], fb[n]
            attrs("/" + n, x, y)
            if isinstance(x, h5py.Dataset) and "/" + n not in skip:
                if x.dtype != y.dtype or x.shape != y.shape or not _same_value(x[()], y[()]):
                    diffs.append(f"/{n} differs")
    return diffs
