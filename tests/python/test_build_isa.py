"""bipedmc.isa: the engine's instruction set (CMake BIPEDMC_ISA), the one the CLI reports and the
root attribute isa of the files the module writes."""
import h5py

import bipedmc


def test_isa_is_the_cli_build_and_is_recorded(cli, paper_file, tmp_path):
    assert bipedmc.isa in ("generic", "x86-64-v3")
    assert f"(instruction set {bipedmc.isa})" in cli("--version").stdout
    bipedmc.simulate(bipedmc.Study(paper_file)).write(tmp_path / "py.h5")
    with h5py.File(tmp_path / "py.h5", "r") as f:
        # Fixed-length strings (issue #31): h5py reads them as bytes.
        assert f.attrs["isa"].decode() == bipedmc.isa
        assert f.attrs["version"].decode() == bipedmc.__version__
