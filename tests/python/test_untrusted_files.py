"""bipedmc.load of a damaged simulate file (issue #31): what indexes anything is checked first, a
problem is a ValueError naming the file and dataset, never a crash; a file of another kind is
refused; a file of the earliest HDF5 format says that it cannot be checked for damage."""
import shutil

import bipedmc
import h5py
import numpy as np
import pytest

from conftest import SOURCE


@pytest.fixture
def sim(cli, paper_file, tmp_path):
    p = tmp_path / "sim.h5"
    cli("simulate", paper_file, "--out", p)
    return p


def test_a_sound_simulate_file_loads(sim):
    s = bipedmc.load(sim)
    assert s.metrics["max_abs_e"] is not None


def test_a_status_code_out_of_range_is_refused(sim):
    with h5py.File(sim, "r+") as f:
        f.attrs["status_code"] = np.int64(63744)
    with pytest.raises(ValueError, match=f"{sim}: /@status_code: code 63744 is not one of the"):
        bipedmc.load(sim)


@pytest.mark.parametrize("change", ["columns", "rows"])
def test_a_series_of_the_wrong_shape_is_refused(sim, change):
    with h5py.File(sim, "r+") as f:
        e = f["trajectory/e"][()]
        del f["trajectory/e"]
        f["trajectory/e"] = e[:, :2] if change == "columns" else e[:-5]
    with pytest.raises(ValueError, match=f"{sim}: /trajectory/e: "):
        bipedmc.load(sim)


def test_gains_of_the_wrong_size_are_refused(sim):
    with h5py.File(sim, "r+") as f:
        del f["controller/alpha"]
        f["controller/alpha"] = np.zeros(2)
    with pytest.raises(ValueError, match=f"{sim}: /controller/alpha: 2 values, not 3"):
        bipedmc.load(sim)


def test_a_file_of_another_kind_is_refused(cli, sim, tmp_path):
    tune = tmp_path / "t.h5"
    cli("tune", SOURCE / "studies" / "paper_tune.toml", "--gain-sets", "2", "--samples", "2", "--quiet",
        "--out", tune, check=False)
    assert tune.exists()
    with pytest.raises(Exception, match=f"{tune} is not a bipedmc campaign file"):
        bipedmc.load(tune)
    with h5py.File(sim, "r+") as f:  # no samples: read as a simulate file, refused by its kind
        f.attrs["kind"] = "sensitivity"
    with pytest.raises(ValueError, match=f"{sim}: /@kind: a sensitivity file: bipedmc.load reads campaign"):
        bipedmc.load(sim)


def test_an_old_simulate_file_loads_with_the_note(tmp_path, capfd):
    old = tmp_path / "old.h5"
    shutil.copyfile(SOURCE / "results" / "paper_simulate.h5", old)
    with h5py.File(old, "r") as f:
        assert h5py.check_string_dtype(f.attrs.get_id("study_text").dtype).length is None  # variable-length
    bipedmc.load(old)
    err = capfd.readouterr().err
    assert f"note: {old} is of the earliest HDF5 format" in err
    assert err.count("\n") == 1
