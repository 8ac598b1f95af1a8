"""Campaign files of another metric layout (issue #32) and of damaged shapes (issue #31): a file an
older bipedmc wrote, without a metric added since, stays readable — report, search, requirements
and Python load it and say what is missing —, while a metric dataset of the wrong shape is refused
with one line naming the file and the dataset (exit 2), never read out of bounds."""
import h5py
import numpy as np
import pytest

import bipedmc
from conftest import paper_text


def _older(path, drop=("chatter_frequency", "torque_limit_active")):
    """Makes `path` look written before the metrics `drop` existed: their datasets removed and
    the layout attribute without them."""
    with h5py.File(path, "r+") as f:
        for name in drop:
            del f["metrics/" + name]
        layout = f.attrs["metrics"]
        layout = layout.decode() if isinstance(layout, bytes) else str(layout)
        kept = [m for m in layout.split(",") if m.split("[")[0] not in drop]
        f.attrs["metrics"] = ",".join(kept)


def test_a_file_without_newer_metrics_is_read_and_says_so(cli, tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(paper_text())
    f = tmp_path / "c.h5"
    cli("campaign", study, "--out", f, "--quiet", "--no-search")
    before = bipedmc.load(f)
    _older(f)
    p = cli("report", f)
    md = (tmp_path / "c.report.md").read_text()
    assert "Metrics not in this file" in md and "chatter_frequency, torque_limit_active" in md
    import json

    j = json.loads((tmp_path / "c.report.json").read_text())
    assert j["missing_metrics"] == "chatter_frequency, torque_limit_active"
    cli("search", f)  # the search reads it too
    c = bipedmc.load(f)
    assert np.isnan(c.metrics["chatter_frequency"]).all()
    assert c.metrics["max_abs_e"].tobytes() == before.metrics["max_abs_e"].tobytes()
    assert p.returncode == 0


def test_a_metric_of_the_wrong_shape_is_refused_in_one_line(cli, tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(paper_text())
    f = tmp_path / "c.h5"
    cli("campaign", study, "--out", f, "--quiet", "--no-search")
    with h5py.File(f, "r+") as h:
        rows = h["metrics/peak_tau"].shape[0]
        del h["metrics/peak_tau"]
        h["metrics/peak_tau"] = np.zeros((rows - 3, 6))
    p = cli("report", f, check=False)
    assert p.returncode == 2, p.stderr
    assert p.stderr.count("\n") == 1 and "/metrics/peak_tau" in p.stderr and str(f) in p.stderr
    with pytest.raises(Exception, match="metrics/peak_tau"):
        bipedmc.load(f)
