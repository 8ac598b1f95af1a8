"""The analysis scripts under the failure rules of issue #27 (src/campaign/README.md, "Failures"):
a closed-loop failure is a censored observation ranked beyond every ok value, design failures and
pending samples enter no statistic.  A small synthetic campaign file is written with h5py, so
these tests need neither the bipedmc binary nor its Python module:

    /usr/bin/python3 -m pytest -q tests/python/test_analysis_failures.py

The synthetic campaign (14 samples, mu_limit = 0.4):

    index  status               mu_required   note
    0      design_infeasible    0.01          no controller: must not count (value deliberately finite)
    1,3,4,6,8,10,12  ok         0.10 0.20 0.30 0.35 0.38 0.40 0.45
    2      slip                 0.05          censored: an exceedance whatever its stored value
    5      contact_lost         +inf
    7      slip                 0.41
    9      integration_failed   NaN           closed loop, NaN metrics
    11     slip                 0.43
    13     pending (-1)         0.02          in no statistic

so 7 ok + 5 closed-loop failures = 12 samples with a controller, P(mu <= 0.4) = 6/12 (the old
rule, ok and contact_lost only, gave 6/8), the 95 % quantile is "> 0.45" and the worst sample is
#2 (slip), the worst ok #12.
"""
import importlib.util
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

sys.dont_write_bytecode = True  # no __pycache__ in analysis/
ROOT = pathlib.Path(__file__).resolve().parents[2]
ANALYSIS = ROOT / "analysis"
PYTHON = "/usr/bin/python3"
ENV = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")  # the scripts run as subprocesses leave no __pycache__
sys.path.insert(0, str(ANALYSIS))

h5py = pytest.importorskip("h5py")

NAMES = ["ok", "unreachable", "singular", "integration_failed", "contact_lost", "design_infeasible",
         "numerical", "slip", "design_unreachable"]
CLASSES = ["ok", "closed_loop", "closed_loop", "closed_loop", "closed_loop", "design", "closed_loop",
           "closed_loop", "design"]
OK, INTEGRATION_FAILED, CONTACT_LOST, DESIGN_INFEASIBLE, SLIP, PENDING = 0, 3, 4, 5, 7, -1

STATUS = [DESIGN_INFEASIBLE, OK, SLIP, OK, OK, CONTACT_LOST, OK, SLIP, OK, INTEGRATION_FAILED, OK, SLIP, OK, PENDING]
MU = [0.01, 0.10, 0.05, 0.20, 0.30, np.inf, 0.35, 0.41, 0.38, np.nan, 0.40, 0.43, 0.45, 0.02]
OK_ROWS = [1, 3, 4, 6, 8, 10, 12]
N = len(STATUS)
N_CONTROLLER = 12  # 7 ok + 5 closed-loop failures


def load_module(name: str):
    """analysis/<name>.py as a module (the scripts are not a package)."""
    spec = importlib.util.spec_from_file_location(name, ANALYSIS / (name + ".py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


import common  # noqa: E402  analysis/common.py, the module the scripts import (one AnalysisError)

pc = load_module("plot_campaign")


def write_campaign(path: pathlib.Path, classes=CLASSES, codes=NAMES, status=STATUS, with_distribution=None) -> pathlib.Path:
    """A campaign file with the datasets and attributes plot_campaign.py reads (and, with
    `with_distribution`, those of plot_distributions.py)."""
    status = np.asarray(status, dtype=np.int64)
    n = status.size
    ok = status == OK
    rank = np.zeros(n)
    rank[ok] = np.arange(1, ok.sum() + 1)  # 1..7 over the ok rows, in index order
    failed = ~ok
    rng = np.random.default_rng(3)
    pert = np.zeros((n, 20))
    pert[:, [0, 5, 10]] = rng.uniform(0.0, 0.4, size=(n, 3))  # m1, I1, l1 vary; the rest is zero
    max_abs_e = np.column_stack([1e-4 * rank, 2e-4 * rank, 3e-4 * rank])  # [m, m, rad]: ok worst at #12
    max_abs_e[failed] = 1e-5  # the values up to the failure: small, censored
    normal = np.column_stack([300.0 - rank, 60.0 - rank])  # low is bad: ok worst (min) at #12
    normal[failed] = [280.0, 55.0]
    normal[status == CONTACT_LOST] = [250.0, -3.0]
    peak_tau = np.tile(100.0 + rank[:, None], (1, 6))
    peak_tau[failed] = 90.0
    nu = np.tile(0.1 * rank[:, None], (1, 3))
    nu[failed] = 0.2
    alpha_margin = np.tile(10.0 - rank[:, None], (1, 3))
    alpha_margin[failed] = 5.0
    for row in (status == INTEGRATION_FAILED, status == DESIGN_INFEASIBLE):  # NaN metrics
        for a in (max_abs_e, normal, peak_tau, nu, alpha_margin):
            a[row] = np.nan
    normal[0] = [400.0, 90.0]  # the design failure: finite, and it must not count
    with h5py.File(path, "w") as f:
        f.attrs["study_name"] = "synthetic"
        f.attrs["design"] = "random"
        f.attrs["seed"] = 7
        f.attrs["samples"] = n
        f.attrs["mode"] = "model_error"
        f.attrs["complete"] = 0 if np.any(status < 0) else 1
        f.create_group("campaign").attrs["mu_limit"] = 0.4
        st = f.create_dataset("samples/status", data=status)
        st.attrs["codes"] = np.array(codes, dtype=h5py.string_dtype())
        if classes is not None:
            st.attrs["classes"] = np.array(classes, dtype=h5py.string_dtype())
        p = f.create_dataset("samples/perturbation", data=pert)
        p.attrs["columns"] = np.array(pc.DEFAULT_PARAMS, dtype=h5py.string_dtype())
        f.create_dataset("samples/initial_error", data=np.zeros((n, 6)))
        e = f.create_dataset("metrics/max_abs_e", data=max_abs_e)
        e.attrs["units"] = "m, m, rad"
        e.attrs["columns"] = np.array(["x_h", "y_h", "theta_3"], dtype=h5py.string_dtype())
        f.create_dataset("metrics/mu_required", data=np.asarray(MU[:n], dtype=float)).attrs["units"] = "1"
        fn = f.create_dataset("metrics/min_normal_force", data=normal)
        fn.attrs["units"] = "N"
        fn.attrs["columns"] = np.array(["rear", "front"], dtype=h5py.string_dtype())
        f.create_dataset("metrics/peak_tau", data=peak_tau).attrs["units"] = "N m"
        f.create_dataset("metrics/nu_realized", data=nu).attrs["units"] = "1"
        f.create_dataset("metrics/alpha_margin", data=alpha_margin).attrs["units"] = "1"
        if with_distribution is not None:
            f.create_group("controller").attrs["distribution"] = with_distribution
            bound = np.where(ok, 0.05, 0.04)
            f.create_dataset("metrics/mu_com_bound", data=bound)
    return path


@pytest.fixture
def campaign(tmp_path):
    return write_campaign(tmp_path / "syn.h5")


def by_key(summaries):
    return {s["key"]: s for s in summaries}


def run_figures(path, outdir):
    d = pc.load(str(path))
    metrics = pc.headline_metrics(d)
    png, summaries = pc.fig_distributions(d, metrics, str(outdir / "t_distributions.png"), 60)
    return d, metrics, by_key(summaries), png


# --------------------------------------------------------------------------
# common.py: the one helper
# --------------------------------------------------------------------------

def test_status_classes_fallback_from_names():
    assert common.status_classes(NAMES) == CLASSES
    # an older file: 8 codes, no design_unreachable
    assert common.status_classes(NAMES[:8]) == CLASSES[:8]
    # the attribute wins over the names when the file has it
    assert common.status_classes(["ok", "slip"], ["ok", "design"]) == ["ok", "design"]
    with pytest.raises(common.AnalysisError, match="2 entries for 3 status codes"):
        common.status_classes(["ok", "slip", "numerical"], ["ok", "closed_loop"])
    with pytest.raises(common.AnalysisError, match="unknown class"):
        common.status_classes(["ok", "slip"], ["ok", "broken"])


def test_censored_values_and_quantiles():
    st = common.Statuses(np.array(STATUS), NAMES, CLASSES)
    ranked = common.censored_values(np.array(MU), st)
    assert np.isnan(ranked[[0, 13]]).all()  # design failure, pending
    assert np.isposinf(ranked[[2, 5, 7, 9, 11]]).all()  # every closed-loop failure, whatever its value
    assert ranked[OK_ROWS].tolist() == [0.10, 0.20, 0.30, 0.35, 0.38, 0.40, 0.45]
    assert common.exceedance(ranked, 0.4) == (6, 12)
    q95 = common.censored_quantile(ranked, 0.95)
    assert (q95.censored, q95.bound, q95.text()) == (True, 0.45, "> 0.45")
    q50 = common.censored_quantile(ranked, 0.5)  # rank ceil(0.5 * 12) = 6: an ok value
    assert (q50.censored, q50.value, q50.text()) == (False, 0.40, "0.4")
    low = common.censored_values(np.array(MU), st, low_is_bad=True)
    assert np.isneginf(low[[2, 5, 7, 9, 11]]).all()
    assert common.censored_quantile(low, 0.05).text() == "< 0.1"
    xs, F = common.ecdf(ranked)
    assert F[np.isfinite(xs)][-1] == pytest.approx(7 / 12)  # the ECDF at the worst ok value: 1 - 5/12
    w = common.worst_of(ranked, st)
    assert (w["worst_sample"], w["worst_status"], w["worst_completed"], w["worst_completed_sample"], w["censored"]) \
        == (2, "slip", 0.45, 12, 5)


# --------------------------------------------------------------------------
# plot_campaign.py
# --------------------------------------------------------------------------

def test_plot_campaign_statistics_follow_the_rule(campaign, tmp_path):
    d, metrics, s, png = run_figures(campaign, tmp_path)
    acc = pc.sample_accounting(d)
    assert (acc["ok"], acc["closed_loop"], acc["design"], acc["pending"], acc["with_controller"], acc["done"]) \
        == (7, 5, 1, 1, 12, 13)
    assert acc["closed_loop_by_status"] == {"integration_failed": 1, "contact_lost": 1, "slip": 3}
    assert acc["design_by_status"] == {"design_infeasible": 1}
    assert acc["design_failure_rate"] == pytest.approx(1 / 13)
    assert acc["closed_loop_failure_rate"] == pytest.approx(5 / 12)
    assert acc["failure_rate"] == pytest.approx(6 / 13)

    mu = s["mu_required"]
    assert (mu["n"], mu["n_ok"], mu["censored"]) == (N_CONTROLLER, 7, 5)
    e = mu["mu_limit"]
    assert (e["ok_at_or_below"], e["n"], e["exceed"], e["exceed_ok"], e["exceed_failed"]) == (6, 12, 6, 1, 5)
    assert e["p_at_or_below"] == 6 / 12  # ok at or below / (ok + closed loop); design and pending not counted
    assert (mu["worst_sample"], mu["worst_status"]) == (2, "slip")  # the first closed-loop failure
    assert np.isposinf(mu["worst"])
    assert (mu["worst_completed"], mu["worst_completed_sample"]) == (0.45, 12)
    assert mu["p95"]["censored"] and mu["p95"]["text"] == "> 0.45"
    assert not mu["median"]["censored"] and mu["median"]["value"] == 0.40
    assert mu["p05"]["value"] == 0.10
    assert mu["failed_by_status"] == {"integration_failed": 1, "contact_lost": 1, "slip": 3}

    # max |e_x_h| in mm: ok values 0.1 ... 0.7 mm, the censored 0.01 mm never shows
    ex = s["max_abs_e_x_h"]
    assert ex["p95"]["text"] == "> 0.7" and ex["p05"]["text"] == "0.1"
    assert ex["worst_completed"] == pytest.approx(0.7) and ex["worst_completed_sample"] == 12
    # low is bad: the failures are -inf, the lowest quantiles read "< v"
    front = s["min_normal_force_front"]
    assert front["low_is_bad"] and np.isneginf(front["worst"]) and front["worst_sample"] == 2
    assert (front["worst_completed"], front["worst_completed_sample"]) == (53.0, 12)
    assert front["p05"]["text"] == "< 53"
    assert front["median"]["value"] == 53.0  # rank 6 of 12: the smallest ok value, identifiable
    assert front["p95"]["value"] == 59.0
    # the ECDF of a larger-is-worse metric reaches 1 - failed/n at the worst ok value
    m = {x["key"]: x for x in metrics}["mu_required"]
    xs, F = common.ecdf(m["ranked"])
    assert F[np.isfinite(xs)][-1] == pytest.approx(1 - 5 / 12)

    _, lyap = pc.fig_lyapunov(d, str(tmp_path / "t_lyapunov.png"), 60)
    nu = lyap["nu_realized"]["x_h"]
    assert (nu["n"], nu["censored"], nu["n_violating"], nu["worst_sample"]) == (12, 5, 5, 2)  # failures violate
    am = lyap["alpha_margin"]["x_h"]
    assert (am["n_violating"], am["worst_completed"], am["worst_completed_sample"]) == (5, 3.0, 12)
    for p in (png, tmp_path / "t_lyapunov.png"):
        assert pathlib.Path(p).stat().st_size > 1000


def test_plot_campaign_sensitivity_ties_failures_at_the_bad_end(campaign):
    d = pc.load(str(campaign))
    metrics = pc.headline_metrics(d)
    sens = {s["key"]: s for s in pc.sensitivities(d, metrics, None)}
    m = {x["key"]: x for x in metrics}["mu_required"]
    used = d["st"].with_controller
    assert sens["mu_required"]["n"] == N_CONTROLLER
    expected = common.spearman(d["perturbation"][used, 0], m["ranked"][used])
    assert sens["mu_required"]["spearman"]["m1"] == pytest.approx(expected)
    assert set(sens["mu_required"]["spearman"]) == {"m1", "I1", "l1"}  # the constant ones skipped


def run_plot_campaign(path, out, prefix, cwd):
    """plot_campaign.py on `path` into `out` (exit 0 asserted); the CompletedProcess."""
    p = subprocess.run([PYTHON, str(ANALYSIS / "plot_campaign.py"), str(path), "--outdir", str(out),
                        "--prefix", prefix, "--dpi", "60"], capture_output=True, text=True, env=ENV, cwd=cwd)
    assert p.returncode == 0, p.stderr
    return p


def test_plot_campaign_script(campaign, tmp_path):
    out = tmp_path / "out"
    p = run_plot_campaign(campaign, out, "syn", tmp_path)
    text = p.stdout
    assert "P(mu_required <= 0.4) = 0.5  (6 ok at or below, of 12 with a controller; 6 exceed: 1 ok above, " \
           "5 closed-loop failures)" in text
    assert "samples: ok 7, closed-loop failures 5 (integration_failed 1, contact_lost 1, slip 3), " \
           "no controller 1 (design_infeasible 1), pending 1" in text
    assert "statistics over the 12 with a controller" in text
    mu_row = next(line for line in text.splitlines() if line.startswith("mu_required "))
    assert mu_row.split()[:8] == ["mu_required", "12", "5", "failed", "1", "2", "slip", "0.45"]
    assert mu_row.split()[-3:] == ["0.4", ">", "0.45"]  # median, then p95 "> 0.45"
    assert "excluded" not in text
    for name in ("syn_distributions.png", "syn_sensitivity.png", "syn_lyapunov.png"):
        f = out / name
        assert f.stat().st_size > 1000
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    s = json.loads((out / "syn_campaign_summary.json").read_text())
    assert s["n_used"] == 12 and s["samples"]["design"] == 1
    assert s["closed_loop_failure_rate"] == pytest.approx(5 / 12)
    mu = {m["key"]: m for m in s["metrics"]}["mu_required"]
    assert mu["worst"] == "inf" and mu["worst_status"] == "slip" and mu["censored"] == 5
    assert mu["mu_limit"]["p_at_or_below"] == 0.5
    assert mu["p95"] == {"p": 0.95, "value": "inf", "censored": True, "bound": 0.45, "text": "> 0.45"}


def test_plot_campaign_without_classes_attribute(tmp_path):
    """A file written before issue #27: the classes follow from the names, the same numbers."""
    path = write_campaign(tmp_path / "old.h5", classes=None)
    d, _, s, _ = run_figures(path, tmp_path)
    assert not d["st"].classes_stored
    assert d["classes"] == CLASSES
    e = s["mu_required"]["mu_limit"]
    assert (e["ok_at_or_below"], e["n"], e["exceed"]) == (6, 12, 6)
    assert e["p_at_or_below"] == 0.5
    assert s["mu_required"]["p95"]["text"] == "> 0.45"
    # an older file still: 8 codes (no design_unreachable), no classes
    path = write_campaign(tmp_path / "older.h5", classes=None, codes=NAMES[:8])
    d, _, s, _ = run_figures(path, tmp_path)
    assert pc.sample_accounting(d)["design"] == 1
    assert s["mu_required"]["mu_limit"]["p_at_or_below"] == 0.5
    p = subprocess.run([PYTHON, str(ANALYSIS / "plot_campaign.py"), str(path), "--outdir", str(tmp_path / "o"),
                        "--dpi", "50"], capture_output=True, text=True, env=ENV)
    assert p.returncode == 0, p.stderr
    assert "note: status classes derived from the names" in p.stdout
    assert "P(mu_required <= 0.4) = 0.5 " in p.stdout


def test_plot_campaign_uses_the_stored_classes(tmp_path):
    """The attribute decides: a file that calls integration_failed a design failure gets 11
    samples with a controller (an artificial file, to see that the names are not used)."""
    classes = list(CLASSES)
    classes[INTEGRATION_FAILED] = "design"
    d, _, s, _ = run_figures(write_campaign(tmp_path / "c.h5", classes=classes), tmp_path)
    assert s["mu_required"]["mu_limit"]["n"] == 11
    assert s["mu_required"]["mu_limit"]["p_at_or_below"] == 6 / 11
    assert pc.sample_accounting(d)["design"] == 2


def test_plot_campaign_refuses_bad_statuses(tmp_path):
    bad = write_campaign(tmp_path / "bad.h5", classes=CLASSES[:5])
    p = subprocess.run([PYTHON, str(ANALYSIS / "plot_campaign.py"), str(bad), "--outdir", str(tmp_path)],
                       capture_output=True, text=True, env=ENV)
    assert p.returncode == 2
    assert "attribute `classes` has 5 entries for 9 status codes" in p.stderr
    unknown = write_campaign(tmp_path / "unknown.h5", status=[0, 0, 12] + [0] * 11)
    with pytest.raises(common.AnalysisError, match="status code 12"):
        pc.load(str(unknown))


# --------------------------------------------------------------------------
# plot_distributions.py
# --------------------------------------------------------------------------

def test_plot_distributions_counts_failures(tmp_path):
    status = [s if s != PENDING else OK for s in STATUS]  # plot_distributions refuses pending samples
    a = write_campaign(tmp_path / "a.h5", status=status, with_distribution="pseudo_inverse")
    b = write_campaign(tmp_path / "b.h5", status=[OK] * N, with_distribution="friction_optimal")
    pd_ = load_module("plot_distributions")
    base = pd_.load(str(a))
    row, mu, _, _ = pd_.summary(base, base)
    # sample 13 is ok now, mu 0.02: 8 ok, 7 at or below 0.4, 13 with a controller
    assert (row["ok"], row["closed_loop_failures"], row["design_failures"], row["with_controller"]) == (8, 5, 1, 13)
    assert row["mu_above_limit"] == 6  # 1 ok above 0.4 and the 5 closed-loop failures
    assert row["mu_worst"]["text"] == "failed (5); ok 0.45"
    assert row["mu_p99"]["text"] == "> 0.45"
    assert row["slip"] == 3 and row["contact_lost"] == 1
    p = subprocess.run([PYTHON, str(ANALYSIS / "plot_distributions.py"), str(a), str(b), "--outdir", str(tmp_path),
                        "--prefix", "dist"], capture_output=True, text=True, env=ENV, cwd=ANALYSIS)
    assert p.returncode == 0, p.stderr
    assert "| pseudo_inverse | 8 | 5 (integration_failed 1, contact_lost 1, slip 3) | 1 |" in p.stdout
    assert (tmp_path / "dist.png").stat().st_size > 1000


# --------------------------------------------------------------------------
# plot_campaign.py: the study's requirement limits on the distributions (issue #29)
# --------------------------------------------------------------------------

# (name, condition, units, limit in SI) as src/requirements/requirements.cpp lists them, in its
# order.  Against the synthetic ok values (x_h 0.1..0.7 mm, y_h 0.2..1.4 mm, mu 0.10..0.45, F_y
# rear 293..299 N / front 53..59 N, peak tau 101..107 N m): x_h 0.5 mm, mu 0.4, the front foot's
# 50 N and tau 105 N m lie on the axis; y_h 50 mm, the rear foot's 50 N and tau 150 N m off it.
REQUIREMENTS = [
    ("max_abs_e_x_h", "max|e_x_h| <= 0.0005 m", "m", 5e-4),
    ("max_abs_e_y_h", "max|e_y_h| <= 0.05 m", "m", 0.05),
    ("mu_required", "mu_required <= 0.4", "1", 0.4),
    ("min_normal_force", "min normal force of both feet >= 50 N", "N", 50.0),
    ("peak_tau_rear_knee", "peak |tau_rear_knee| <= 105 N m", "N m", 105.0),
    ("peak_tau_rear_hip", "peak |tau_rear_hip| <= 150 N m", "N m", 150.0),
    ("peak_tau_front_hip", "peak |tau_front_hip| <= 105 N m", "N m", 105.0),
    ("peak_tau_front_knee", "peak |tau_front_knee| <= 150 N m", "N m", 150.0),
    ("peak_tau_front_ankle", "peak |tau_front_ankle| <= 150 N m", "N m", 150.0),
    ("nu_below_one", "realized nu_i < 1 of (20) for every i", "1", 1.0),
    ("alpha_margin", "alpha_i / alpha_required_i >= 1 of (21) for every i", "1", 1.0),
    ("contact_kept", "no foot loses contact during the DSP", "", float("nan")),
]


def add_requirements(path: pathlib.Path, reqs=REQUIREMENTS, verdict="fail") -> pathlib.Path:
    """A /requirements group laid out as CampaignFile::store_requirements writes it
    (src/campaign/campaign_file.cpp, write_requirements_group): pass N x R int64 with the string
    attributes columns, conditions, units and the double attribute limits; all, met; the group's
    done, all_met and the verdict attributes.  The pass/fail values are not what the C++ would
    compute (the script only reads the limits)."""
    strings = h5py.string_dtype()
    with h5py.File(path, "a") as f:
        n = f["samples/status"].shape[0]
        status = f["samples/status"][()]
        r = len(reqs)
        table = np.where(status[:, None] == OK, 1, 0).astype(np.int64) * np.ones((1, r), dtype=np.int64)
        table[status < 0] = -1
        g = f.create_group("requirements")
        g.attrs["description"] = "per-sample pass/fail of the study's [requirements] (src/requirements/README.md)"
        ds = g.create_dataset("pass", data=table)
        ds.attrs["columns"] = np.array([q[0] for q in reqs], dtype=strings)
        ds.attrs["conditions"] = np.array([q[1] for q in reqs], dtype=strings)
        ds.attrs["units"] = np.array([q[2] for q in reqs], dtype=strings)
        ds.attrs["limits"] = np.array([q[3] for q in reqs], dtype=np.float64)
        ds.attrs["description"] = "1 requirement met, 0 not met, -1 sample pending"
        g.create_dataset("all", data=table.min(axis=1))
        met = g.create_dataset("met", data=np.count_nonzero(table == 1, axis=0).astype(np.int64))
        met.attrs["columns"] = np.array([q[0] for q in reqs], dtype=strings)
        g.attrs["done"] = np.int64(np.count_nonzero(status >= 0))
        g.attrs["all_met"] = np.int64(np.count_nonzero(table.min(axis=1) == 1))
        g.attrs["yield_target"] = 0.95
        g.attrs["confidence"] = 0.95
        g.attrs["yield"] = 7 / 13
        g.attrs["yield_interval"] = np.array([0.25, 0.81])
        g.attrs["verdict"] = verdict
        g.attrs["more_samples"] = np.int64(0)
    assert n == N
    return path


@pytest.fixture
def campaign_req(tmp_path):
    return add_requirements(write_campaign(tmp_path / "req.h5"))


def test_read_requirements_as_the_cpp_writes_them(campaign_req):
    with common.open_h5(str(campaign_req)) as f:
        req = common.read_requirements(f)
    assert req.names == tuple(q[0] for q in REQUIREMENTS)
    assert req.units == tuple(q[2] for q in REQUIREMENTS)
    assert req.conditions[3] == "min normal force of both feet >= 50 N"
    assert req.limits[:-1].tolist() == [q[3] for q in REQUIREMENTS[:-1]]  # exact, SI
    assert np.isnan(req.limits[-1])  # contact_kept: no numeric limit
    assert req.limit("max_abs_e_x_h") == 5e-4 and req.limit("min_normal_force") == 50.0
    assert req.rows == N and req.met.tolist() == [7] * len(REQUIREMENTS)
    assert req.attrs["verdict"] == "fail" and req.attrs["done"] == 13
    with pytest.raises(KeyError, match="max_abs_e_theta_3"):
        req.limit("max_abs_e_theta_3")


def test_read_requirements_without_the_group_and_malformed(campaign, tmp_path):
    with common.open_h5(str(campaign)) as f:
        assert common.read_requirements(f) is None
    # one requirement: h5py returns the 1-element attributes as arrays of one, read_attr as scalars
    one = add_requirements(write_campaign(tmp_path / "one.h5"), reqs=[REQUIREMENTS[2]])
    with common.open_h5(str(one)) as f:
        req = common.read_requirements(f)
    assert req.names == ("mu_required",) and req.limits.tolist() == [0.4]
    bad = add_requirements(write_campaign(tmp_path / "bad_req.h5"))
    with h5py.File(bad, "a") as f:
        f["requirements/pass"].attrs["limits"] = np.array([1.0, 2.0])
    with pytest.raises(common.AnalysisError, match="attribute `limits` has 2 entries for 12 columns"):
        pc.load(str(bad))
    p = subprocess.run([PYTHON, str(ANALYSIS / "plot_campaign.py"), str(bad), "--outdir", str(tmp_path)],
                       capture_output=True, text=True, env=ENV)
    assert p.returncode == 2 and "attribute `limits` has 2 entries" in p.stderr


def _capture_figure(monkeypatch):
    """fig_distributions' figure, kept open by replacing the save."""
    figures = []

    def keep(fig, path, dpi=150):
        figures.append(fig)
        fig.savefig(path, dpi=dpi)
        return path

    monkeypatch.setattr(pc.common, "save_figure", keep)
    return figures


def _requirement_lines_on(fig, title):
    """x of the requirement lines (REQ_COLOR, vertical) on the panel titled `title`."""
    import matplotlib.colors as mcolors

    ax = next(a for a in fig.axes if a.get_title() == title)
    return sorted(float(ln.get_xdata()[0]) for ln in ax.get_lines()
                  if mcolors.same_color(ln.get_color(), pc.REQ_COLOR))


def test_plot_campaign_maps_the_requirement_limits(campaign_req, tmp_path, monkeypatch):
    figures = _capture_figure(monkeypatch)
    d, metrics, s, png = run_figures(campaign_req, tmp_path)
    assert pathlib.Path(png).stat().st_size > 1000
    lines = {m["key"]: m.get("requirements") for m in metrics}
    # tracking: m -> mm, the panel's units
    (ex,) = lines["max_abs_e_x_h"]
    assert (ex["value"], ex["unit"], ex["limit"], ex["si_unit"], ex["relation"]) == \
        (pytest.approx(0.5, rel=1e-15), "mm", 5e-4, "m", "<=")
    assert lines["max_abs_e_y_h"][0]["value"] == pytest.approx(50.0, rel=1e-15)
    assert lines["max_abs_e_theta_3"] is None  # not stated
    (mu,) = lines["mu_required"]
    assert (mu["value"], mu["unit"], mu["requirements"]) == (0.4, "1", ["mu_required"])
    # the normal force on both foot panels, low is bad
    for foot in ("rear", "front"):
        (fy,) = lines["min_normal_force_" + foot]
        assert (fy["value"], fy["unit"], fy["relation"], fy["detail"]) == (50.0, "N", ">=", "both feet")
    # peak torque: one line per distinct limit, with its actuators
    tau = {ln["value"]: ln for ln in lines["peak_tau_max"]}
    assert sorted(tau) == [105.0, 150.0]
    assert tau[105.0]["actuators"] == ["rear_knee", "front_hip"]
    assert tau[150.0]["actuators"] == ["rear_hip", "front_knee", "front_ankle"]
    assert tau[150.0]["requirements"] == ["peak_tau_rear_hip", "peak_tau_front_knee", "peak_tau_front_ankle"]
    assert tau[105.0]["detail"] == "rear_knee, front_hip"
    # where they are drawn: on the axis near the values, else named at the edge
    placed = {k: [(round(ln["value"], 9), ln["on_axis"], ln["side"]) for ln in v.get("requirements", [])]
              for k, v in s.items()}
    assert placed["max_abs_e_x_h"] == [(0.5, True, None)]
    assert placed["max_abs_e_y_h"] == [(50.0, False, "high")]
    assert placed["mu_required"] == [(0.4, True, None)]
    assert placed["min_normal_force_front"] == [(50.0, True, None)]
    assert placed["min_normal_force_rear"] == [(50.0, False, "low")]
    assert placed["peak_tau_max"] == [(105.0, True, None), (150.0, False, "high")]
    assert "requirements" not in s["max_abs_e_theta_3"]
    # the lines in the figure, in the panel's units, on the histogram and the ECDF
    (fig,) = figures
    assert _requirement_lines_on(fig, r"max $|e_{x_h}|$") == [pytest.approx(0.5)]
    assert _requirement_lines_on(fig, r"max $|e_{x_h}|$ — ECDF") == [pytest.approx(0.5)]
    assert _requirement_lines_on(fig, r"$\mu_{required}$") == [0.4]
    assert _requirement_lines_on(fig, r"min $F_y$ front foot") == [50.0]
    assert _requirement_lines_on(fig, r"min $F_y$ rear foot") == []  # off the axis: a label at the edge
    assert _requirement_lines_on(fig, r"max$_j$ peak $|\tau_j|$") == [105.0]
    texts = [t.get_text() for a in fig.axes for t in a.texts]
    assert any(t.startswith("requirement ≥ 50 N\n(both feet)\n← off axis") for t in texts)
    assert any(t.startswith("requirement ≤ 150 N·m\n(rear_hip, front_knee, front_ankle)\noff axis →")
               for t in texts)
    assert any(t == r"$\mu$_limit = 0.4" for t in texts)  # both lines of the mu panel named
    assert any(t == "requirement ≤ 0.4" for t in texts)
    legend = [t.get_text() for a in fig.axes if a.get_legend() for t in a.get_legend().get_texts()]
    assert "requirement (limit)" in legend
    # the statistics do not change with the limits drawn
    plain = run_figures(write_campaign(tmp_path / "plain.h5"), tmp_path)[2]
    for key, summary in s.items():
        assert {k: v for k, v in summary.items() if k != "requirements"} == plain[key]


def test_plot_campaign_script_prints_the_requirements(campaign_req, tmp_path):
    out = tmp_path / "out"
    p = run_plot_campaign(campaign_req, out, "req", tmp_path)
    text = p.stdout
    assert "requirements (12, /requirements/pass attributes columns, conditions, units, limits): verdict fail " \
           "(yield 0.5385, target 0.95 at confidence 0.95)" in text
    rows = {line.split()[0]: line for line in text.splitlines() if line.split() and line.split()[0] in
            {q[0] for q in REQUIREMENTS}}
    assert rows["max_abs_e_x_h"].endswith("<= 0.5 mm on max_abs_e_x_h")
    assert rows["max_abs_e_y_h"].endswith("<= 50 mm on max_abs_e_y_h (off axis)")
    assert rows["min_normal_force"].endswith(">= 50 N on min_normal_force_rear (off axis), min_normal_force_front")
    assert rows["peak_tau_rear_hip"].endswith("<= 150 N m on peak_tau_max (off axis)")
    assert "0.0005  m     7/13" in rows["max_abs_e_x_h"]
    assert rows["nu_below_one"].endswith("not drawn: the line at 1 of the Lyapunov figure")
    assert rows["contact_kept"].endswith("not drawn: no numeric limit")
    assert (out / "req_distributions.png").stat().st_size > 1000
    s = json.loads((out / "req_campaign_summary.json").read_text())
    r = s["requirements"]
    assert (r["n"], r["verdict"], r["done"]) == (12, "fail", 13)
    e = {x["name"]: x for x in r["entries"]}
    assert (e["max_abs_e_x_h"]["limit"], e["max_abs_e_x_h"]["unit"], e["max_abs_e_x_h"]["panel_unit"]) == \
        (5e-4, "m", "mm")
    assert e["max_abs_e_x_h"]["value"] == pytest.approx(0.5, rel=1e-15)
    assert e["min_normal_force"]["panels"] == ["min_normal_force_rear", "min_normal_force_front"]
    assert e["min_normal_force"]["off_axis"] == ["min_normal_force_rear"]
    assert e["contact_kept"]["limit"] == "nan" and e["contact_kept"]["panels"] == []
    m = {x["key"]: x for x in s["metrics"]}
    assert [ln["value"] for ln in m["peak_tau_max"]["requirements"]] == [105.0, 150.0]


def test_plot_campaign_without_requirements_draws_none(campaign, tmp_path, monkeypatch):
    figures = _capture_figure(monkeypatch)
    d, metrics, s, png = run_figures(campaign, tmp_path)
    assert d["requirements"] is None
    assert not any("requirements" in m for m in metrics) and not any("requirements" in v for v in s.values())
    (fig,) = figures
    for title in [a.get_title() for a in fig.axes if a.get_title()]:
        assert _requirement_lines_on(fig, title) == []
    texts = [t.get_text() for a in fig.axes for t in a.texts]
    assert not any("requirement" in t for t in texts)
    legend = [t.get_text() for a in fig.axes if a.get_legend() for t in a.get_legend().get_texts()]
    assert "requirement (limit)" not in legend and r"$\mu$_limit" in legend
    out = tmp_path / "out"
    p = subprocess.run([PYTHON, str(ANALYSIS / "plot_campaign.py"), str(campaign), "--outdir", str(out),
                        "--prefix", "plain", "--dpi", "60"], capture_output=True, text=True, env=ENV, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "requirement" not in p.stdout
    assert "requirements" not in json.loads((out / "plain_campaign_summary.json").read_text())
    assert (out / "plain_distributions.png").stat().st_size > 1000


def test_plot_margin_writes_a_mixed_sign_worst_point_as_a_study():
    # Issue #29: a worst point of a symmetric box has errors of both signs within a group; the
    # replay study plot_margin.py writes states them signed per link (it used to exit 2), and the
    # study reader gives them back exactly.
    import bipedmc

    pm = load_module("plot_margin")
    point = {"%s%d" % (g, j): 0.0 for g in pm.GROUPS for j in range(1, 6)}
    point.update({"m1": 0.4, "m2": -0.4, "I3": -0.25, "l5": 0.1, "d1": -0.0999999})
    point.update({n: 0.0 for n in ("e_x_h", "e_y_h", "e_theta_3", "e_x_h_dot", "e_y_h_dot", "e_theta_3_dot")})
    text = pm.replay_study((ROOT / "studies" / "paper.toml").read_text(), point, "model_error")
    s = bipedmc.Study.from_toml(text)
    # The study as bipedmc writes it back: a mixed group signed, a one-signed group as magnitudes
    # with its direction.
    assert list(s.perturbation.m) == [0.4, -0.4, 0.0, 0.0, 0.0]
    assert list(s.perturbation.I) == [0.0, 0.0, 0.25, 0.0, 0.0]
    assert list(s.perturbation.d) == [0.0999999, 0.0, 0.0, 0.0, 0.0]
    assert s.perturbation.direction == {"m": 1, "I": -1, "l": 1, "d": -1}
    point["m3"] = -1.0
    with pytest.raises(pm.AnalysisError, match="magnitude >= 1"):
        pm.replay_study("", point, "model_error")
