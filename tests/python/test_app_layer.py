"""The Python module and the command line run the same application pipelines (src/app/):
a campaign file with its requirements, and a replay of a row or of a stored worst point, equal
the CLI's bit for bit, on a study with requirements (studies/paper_margin.toml) and on one whose
samples vary implementation factors and sense with noise (issue #32)."""
import numpy as np
import pytest

import bipedmc
from conftest import SOURCE, same_h5

SKIP = {"/metrics/wall_time"}
# A simulate file's wall time, and the path it was replayed from (the same file either way).
SIM_SKIP = {"/@wall_time"}


def _with_campaign(text: str, changes: dict) -> str:
    """`text` with the [campaign] keys of `changes` set (replaced or added)."""
    lines, section, seen = [], "", set()
    for line in text.splitlines():
        if line.startswith("["):
            if section == "[campaign]":
                lines += [f"{k} = {v}" for k, v in changes.items() if k not in seen]
            section = line.strip()
        key = line.split("=")[0].strip()
        if section == "[campaign]" and key in changes:
            line = f"{key} = {changes[key]}"
            seen.add(key)
        lines.append(line)
    if section == "[campaign]":
        lines += [f"{k} = {v}" for k, v in changes.items() if k not in seen]
    return "\n".join(lines) + "\n"


SMALL = {"samples": 12, "block": 6, "seed": 5, "worst_case_starts": 1, "worst_case_evaluations": 4}


@pytest.fixture
def margin_file(tmp_path):
    """studies/paper_margin.toml (its [requirements] and yield target), 12 samples."""
    p = tmp_path / "paper_margin_small.toml"
    p.write_text(_with_campaign((SOURCE / "studies" / "paper_margin.toml").read_text(), SMALL))
    return p


@pytest.fixture
def factors_file(tmp_path):
    """The paper's case at 1 kHz with noisy sensors and, per sample, a delay, a noise scale and
    a ground friction of [implementation_uncertainty]; LHS (its points depend on N)."""
    text = (SOURCE / "studies" / "paper.toml").read_text()
    text = _with_campaign(text, dict(SMALL, design='"lhs"'))
    text += """
[implementation]
control_rate = 1000
noise_theta = [2e-4, 2e-4, 2e-4, 2e-4, 2e-4]
noise_theta_dot = [2e-3, 2e-3, 2e-3, 2e-3, 2e-3]

[implementation_uncertainty]
delay = [0, 1]
noise_scale = [0.5, 2]
ground_mu = [0.45, 1.0]
"""
    p = tmp_path / "factors_small.toml"
    p.write_text(text)
    return p


def test_campaign_with_requirements_equals_the_cli_file(cli, margin_file, tmp_path):
    p = cli("campaign", margin_file, "--out", tmp_path / "cli.h5", "--quiet", check=False)
    assert p.returncode in (0, 1, 4), p.stderr  # the yield verdict decides the status
    assert "verdict" in p.stdout
    c = bipedmc.campaign(bipedmc.Study(margin_file), out=tmp_path / "py.h5", progress=False)
    assert same_h5(tmp_path / "cli.h5", tmp_path / "py.h5", skip=SKIP) == []
    import h5py

    with h5py.File(tmp_path / "py.h5", "r") as f:
        assert "requirements" in f and f["requirements/pass"].shape[0] == 12
    assert c.verdict in ("pass", "fail", "inconclusive")
    # The per-sample table through the module is the stored one, from the file and from memory.
    names, table = c.requirement_results()
    with h5py.File(tmp_path / "cli.h5", "r") as f:
        stored = f["requirements/pass"][()]
        columns = [x.decode() if isinstance(x, bytes) else str(x) for x in f["requirements/pass"].attrs["columns"]]
    assert names == columns and table.tobytes() == stored.astype(table.dtype).tobytes()
    m_names, m_table = bipedmc.campaign(bipedmc.Study(margin_file), progress=False).requirement_results()
    assert m_names == names and m_table.tobytes() == table.tobytes()


def test_campaign_with_factors_and_noise_equals_the_cli_file(cli, factors_file, tmp_path):
    cli("campaign", factors_file, "--out", tmp_path / "cli.h5", "--quiet", check=False)
    c = bipedmc.campaign(bipedmc.Study(factors_file), out=tmp_path / "py.h5", progress=False)
    assert same_h5(tmp_path / "cli.h5", tmp_path / "py.h5", skip=SKIP) == []
    assert c.factor_names == ["delay", "ground_mu", "noise_scale"]
    assert c.factors.shape == (12, 3)
    # In memory: the same factors and rows.
    m = bipedmc.campaign(bipedmc.Study(factors_file), progress=False)
    assert m.factors.tobytes() == c.factors.tobytes()
    assert m.metrics["mu_required"].tobytes() == c.metrics["mu_required"].tobytes()


def _same_metrics(sim, campaign, i):
    for name, a in campaign.metrics.items():
        if name == "wall_time":
            continue
        assert np.asarray(sim.metrics[name]).tobytes() == np.asarray(a[i]).tobytes(), name


def test_replay_of_a_row_is_the_row_and_the_cli_replay(cli, factors_file, tmp_path):
    """A row's replay has its implementation factors and noise stream (seed, i): its metrics are
    the campaign's row bit for bit, from the file, from memory, and from the study; its file is
    the CLI's replay file."""
    cfile = tmp_path / "c.h5"
    c = bipedmc.campaign(bipedmc.Study(factors_file), out=cfile, progress=False)
    m = bipedmc.campaign(bipedmc.Study(factors_file), progress=False)
    study = bipedmc.Study(factors_file)
    for i in (0, 7, 11):
        r = c.replay(i)
        _same_metrics(r, c, i)
        _same_metrics(m.replay(i), c, i)
        _same_metrics(bipedmc.simulate(study, sample=i, samples=12), c, i)
        r.write(tmp_path / f"py_{i}.h5")
        cli("simulate", "--from", cfile, "--sample", i, "--out", tmp_path / f"cli_{i}.h5", check=False)
        assert same_h5(tmp_path / f"cli_{i}.h5", tmp_path / f"py_{i}.h5", skip=SIM_SKIP) == []
    # The factors change the row: with the study's implementation (no factors), sample 7 differs.
    plain = bipedmc.simulate(study, perturbation=c.perturbation[7])
    assert plain.metrics["max_abs_e"].tobytes() != c.metrics["max_abs_e"][7].tobytes()


def test_replay_of_a_worst_point_is_the_cli_replay(cli, margin_file, tmp_path):
    cfile = tmp_path / "c.h5"
    c = bipedmc.campaign(bipedmc.Study(margin_file), out=cfile, progress=False)
    r = c.replay(worst="mu_required")
    best = c.worst_case["mu_required"]["best"]
    if r.status == "ok":  # a failure's stored value is the held one (the series end at the failure)
        assert r.metrics["mu_required"] == float(best["best_value"])
    r.write(tmp_path / "py.h5")
    cli("simulate", "--from", cfile, "--worst", "mu_required", "--out", tmp_path / "cli.h5", check=False)
    assert same_h5(tmp_path / "cli.h5", tmp_path / "py.h5", skip=SIM_SKIP) == []
    with pytest.raises(ValueError, match="stored: tracking_ratio"):
        c.replay(worst="nonsense")
    with pytest.raises(ValueError, match="exactly one"):
        c.replay(1, worst="mu_required")
    with pytest.raises(ValueError, match="outside"):
        c.replay(12)


# The requirements of the factor study's margin and synthesis tests: a friction floor the factor
# box reaches, contact, and a yield target the small runs can decide.
FACTORS_REQUIREMENTS = """
[requirements]
mu_available = 0.45
contact_kept = true
yield = 0.5
confidence = 0.9
"""


def test_margin_equals_the_cli_margin(cli, factors_file, tmp_path):
    """The margins of a study with factors and sensing noise: Python's JSON is the CLI's file, but
    for the thread count and the wall time."""
    import json

    text = factors_file.read_text() + FACTORS_REQUIREMENTS + """
[margin]
samples = 6
tolerance = 0.25
k_max = 2
evaluations = 3
oat_max = 1
"""
    study_path = tmp_path / "factors_margin.toml"
    study_path.write_text(text)
    p = cli("margin", study_path, "--only", "parameters", "-q", "--json", tmp_path / "m.json", "--markdown",
            tmp_path / "m.md", check=False)
    assert p.returncode in (0, 1), p.stderr
    m = bipedmc.margin(bipedmc.Study(study_path), only="parameters", progress=False)
    a = json.loads((tmp_path / "m.json").read_text())
    b = dict(m.json)
    for j in (a, b):
        j.pop("threads", None)
        j.pop("wall_time_s", None)
        j.pop("study", None)  # the path as given
    assert a == b
    assert m.fails_own_study == (p.returncode == 1)
    assert m.k_star == a["parameters"]["deterministic"]["k_star"]


def test_synthesize_equals_the_cli_file(cli, factors_file, tmp_path):
    """Robust synthesis of a study with factors and sensing noise (issue #28): Python's file is
    the CLI's bit for bit (but the study's path as given), its typed result says what the file
    holds, and the written study carries the final gains."""
    import h5py

    text = factors_file.read_text() + FACTORS_REQUIREMENTS + """
[margin]
evaluations = 4

[synthesis]
eta_scale = [0.5, 2]
inner_evaluations = 6
iterations = 2
samples = 2
verify_margins = false
"""
    study_path = tmp_path / "factors_synthesis.toml"
    study_path.write_text(text)
    p = cli("synthesize", study_path, "-q", "--out", tmp_path / "cli.h5", "--write-study", tmp_path / "cli.toml",
            check=False)
    assert p.returncode in (0, 1), p.stderr
    s = bipedmc.synthesize(bipedmc.Study(study_path), out=str(tmp_path / "py.h5"), progress=False)
    assert same_h5(tmp_path / "cli.h5", tmp_path / "py.h5", skip={"/@study_path"}) == []
    assert s.certified == (p.returncode == 0)
    with h5py.File(tmp_path / "py.h5", "r") as f:
        assert list(f["result/y"][()]) == s.y
        assert int(f.attrs["simulations"]) == s.simulations
        assert len(f["iterations/objective"]) == len(s.iterations)
        assert int(f["verification"].attrs["all_met"]) == s.verification["all_met"]
    assert list(s.gains) == [f"eta_{k}" for k in range(1, 6)]
    written = bipedmc.Study(tmp_path / "cli.toml")
    assert list(written.controller.eta) == s.values


def test_synthesize_front_equals_the_cli_file(cli, factors_file, tmp_path):
    """The box-scale front (issue #28): one synthesis per scale k of the parameter box.  Python's
    file is the CLI's bit for bit, its typed front is the file's /front, and the written study is
    the CLI's."""
    import h5py

    text = factors_file.read_text() + FACTORS_REQUIREMENTS + """
[margin]
evaluations = 4

[synthesis]
eta_scale = [0.5, 2]
inner_evaluations = 6
iterations = 2
samples = 2
verify_margins = false
box_scale = [0.5, 1]
box_scale_points = 2
"""
    study_path = tmp_path / "factors_front.toml"
    study_path.write_text(text)
    p = cli("synthesize", study_path, "-q", "--out", tmp_path / "cli.h5", "--write-study", tmp_path / "cli.toml",
            check=False)
    assert p.returncode in (0, 1), p.stderr
    s = bipedmc.synthesize(bipedmc.Study(study_path), out=str(tmp_path / "py.h5"), progress=False)
    assert same_h5(tmp_path / "cli.h5", tmp_path / "py.h5", skip={"/@study_path"}) == []
    assert s.front is not None
    assert [x["k"] for x in s.front["points"]] == [0.5, 1.0]
    with h5py.File(tmp_path / "py.h5", "r") as f:
        assert list(f["front/k"][()]) == [0.5, 1.0]
        assert int(f["front"].attrs["chosen"]) == s.front["chosen"]
        assert [bool(c) for c in f["front/certified"][()]] == [x["certified"] for x in s.front["points"]]
        assert int(f["front"].attrs["complete"]) == 1
    chosen = s.front["points"][s.front["chosen"]]
    assert chosen["y"] == s.y
    assert s.certified == chosen["certified"] == (p.returncode == 0)
    assert (tmp_path / "cli.toml").read_text() == s.study.source_text.replace(str(tmp_path / "py.h5"), str(tmp_path / "cli.h5"))
