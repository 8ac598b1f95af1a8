"""simulate(): the CLI's simulate file bit for bit, NumPy views, replays, no memory growth."""
import resource

import h5py
import numpy as np

import bipedmc
from conftest import same_h5


def test_simulate_equals_the_cli_file(cli, paper_file, tmp_path):
    cli("simulate", paper_file, "--out", tmp_path / "cli.h5")
    sim = bipedmc.simulate(bipedmc.Study(paper_file))
    sim.write(tmp_path / "py.h5")
    # Every dataset and attribute bit for bit but the measured wall time.
    assert same_h5(tmp_path / "cli.h5", tmp_path / "py.h5", skip={"/@wall_time"}) == []
    assert sim.status == "ok" and sim.ok
    with h5py.File(tmp_path / "cli.h5", "r") as f:
        for name, a in sim.series.items():
            assert a.tobytes() == f["trajectory"][name][()].tobytes(), name
    assert sim.t.shape == (101,) and sim.theta.shape == (101, 5) and sim.tau.shape == (101, 6)
    assert sim.metrics["max_abs_e"].shape == (3,)
    assert sim.metrics["max_abs_e"][0] == np.max(np.abs(sim.e[:, 0]))


def test_series_are_read_only_views_of_the_result(paper_file):
    sim = bipedmc.simulate(bipedmc.Study(paper_file))
    assert not sim.theta.flags.writeable and not sim.theta.flags.owndata
    assert sim.theta.base is not None
    # Two views of the same series share memory: no copy per access.
    assert np.shares_memory(sim.series["theta"], sim.theta)


def test_replay_equals_cli_simulate_sample(cli, paper_file, tmp_path):
    # The paper's design is a Latin hypercube: sample 5 depends on N, given on both sides.
    cli("simulate", paper_file, "--sample", 5, "--samples", 1000, "--out", tmp_path / "cli5.h5")
    sim = bipedmc.simulate(bipedmc.Study(paper_file), sample=5, samples=1000)
    sim.write(tmp_path / "py5.h5")
    assert same_h5(tmp_path / "cli5.h5", tmp_path / "py5.h5", skip={"/@wall_time"}) == []
    loaded = bipedmc.load(tmp_path / "cli5.h5")
    assert isinstance(loaded, bipedmc.Simulation)
    assert loaded.e.tobytes() == sim.e.tobytes() and loaded.status == sim.status
    assert loaded.metrics["max_abs_e"].tobytes() == sim.metrics["max_abs_e"].tobytes()


def _rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 2**20


def test_no_memory_growth_over_1000_simulations():
    # The nominal DSP on a 0.5 ms output grid: ~200 rows x 70 columns (~110 kB) per result, so a
    # leaked result per call would add ~110 MB over 1000 calls.  (A 0.02 s DSP loses contact at
    # once: its series end at the failure, 2 rows.)
    study = bipedmc.Study({"integrator": {"dt_output": 5e-4}})
    for _ in range(100):
        sim = bipedmc.simulate(study)
        _ = sim.theta, sim.metrics
    before = _rss_mb()
    for _ in range(1000):
        sim = bipedmc.simulate(study)
        _ = sim.theta, sim.series, sim.metrics
    growth = _rss_mb() - before
    assert sim.status == "ok" and sim.t.shape == (201,)
    assert growth < 10.0, f"resident memory grew by {growth:.1f} MB over 1000 simulate calls"
