"""campaign(): the CLI's file bit for bit, in memory == on file, threads run in parallel,
Ctrl-C, load, report, compare, design, tune."""
import os
import signal
import threading
import time

import numpy as np
import pytest

import bipedmc
from conftest import paper_text, same_h5

SKIP = {"/metrics/wall_time"}


def test_campaign_file_equals_the_cli_file(cli, paper_file, tmp_path):
    cli("campaign", paper_file, "--threads", 2, "--out", tmp_path / "cli.h5", "--quiet")
    c = bipedmc.campaign(bipedmc.Study(paper_file), threads=1, out=tmp_path / "py.h5", progress=False)
    assert same_h5(tmp_path / "cli.h5", tmp_path / "py.h5", skip=SKIP) == []
    assert c.has_worst_case and c.done == 16 and c.path == str(tmp_path / "py.h5")
    # In memory: the same rows, and saved it is the CLI's file without the search.
    m = bipedmc.campaign(bipedmc.Study(paper_file), threads=2, progress=False)
    assert m.path == "" and m.done == 16
    assert m.status.tobytes() == c.status.tobytes()
    assert m.perturbation.tobytes() == c.perturbation.tobytes()
    for name, a in m.metrics.items():
        if name != "wall_time":
            assert a.tobytes() == c.metrics[name].tobytes(), name
    m.save(tmp_path / "mem.h5")
    cli("campaign", paper_file, "--out", tmp_path / "cli_nosearch.h5", "--quiet", "--no-search")
    assert same_h5(tmp_path / "cli_nosearch.h5", tmp_path / "mem.h5", skip=SKIP) == []


def test_table_load_replay_and_report(paper_file, tmp_path):
    study = bipedmc.Study(paper_file)
    c = bipedmc.campaign(study, samples=8, out=tmp_path / "c.h5", progress=False, search=False)
    assert c.perturbation.shape == (8, 26) and c.metrics["max_abs_e"].shape == (8, 3)
    frame = c.frame
    if frame is not None:
        assert frame.shape[0] == 8 and "max_abs_e.x_h" in frame and "m1" in frame.columns
        assert frame["max_abs_e.x_h"].to_numpy().tobytes() == c.metrics["max_abs_e"][:, 0].tobytes()
    loaded = bipedmc.load(tmp_path / "c.h5")
    assert isinstance(loaded, bipedmc.Campaign) and loaded.metrics["peak_tau"].tobytes() == c.metrics["peak_tau"].tobytes()
    i = c.worst("max_abs_e")
    assert np.nanmax(c.metrics["max_abs_e"][i]) == np.nanmax(c.metrics["max_abs_e"])
    low = c.worst("min_normal_force", low_is_bad=True)
    assert np.nanmin(c.metrics["min_normal_force"][low]) == np.nanmin(c.metrics["min_normal_force"])
    r = c.replay(i)
    assert r.metrics["max_abs_e"].tobytes() == c.metrics["max_abs_e"][i].tobytes()
    rep = bipedmc.report(c)
    assert rep.samples == 8 and rep.done == 8 and "#" in rep.markdown
    assert bipedmc.report(tmp_path / "c.h5").json == rep.json


def test_compare_two_seeds(paper_file):
    study = bipedmc.Study(paper_file)
    a = bipedmc.campaign(study, samples=8, seed=1, progress=False)
    b = bipedmc.campaign(study, samples=8, seed=2, progress=False)
    cmp = bipedmc.compare(a, b, bootstrap=200)
    assert cmp.verdict in ("same", "improved", "regressed") and cmp.markdown


def _thread_cpu():
    """CPU seconds (user + system) of every thread of this process, by thread id."""
    ticks = os.sysconf("SC_CLK_TCK")
    out = {}
    for tid in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{tid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            out[tid] = (int(fields[11]) + int(fields[12])) / ticks
        except FileNotFoundError:
            pass
    return out


def test_threads_share_the_work_and_release_the_gil(paper_file):
    study = bipedmc.Study(paper_file)
    ticks = []
    stop = threading.Event()

    def python_thread():  # runs only while the campaign has released the GIL
        while not stop.is_set():
            ticks.append(1)
            time.sleep(0.001)

    t = threading.Thread(target=python_thread)
    t.start()
    before = _thread_cpu()
    bipedmc.campaign(study, samples=4096, threads=2, progress=False)
    after = _thread_cpu()
    stop.set()
    t.join()
    used = sorted((after[k] - before.get(k, 0.0) for k in after), reverse=True)
    total = sum(used)
    # Two OpenMP threads each computed a good share of the 4096 samples (~1 s here, more
    # than 0.05 s on a machine 4x faster) ...
    assert len(used) >= 2 and used[1] > 0.2 * total, f"CPU per thread {used}"
    # ... and Python ran meanwhile (about one tick per ms of the campaign).
    assert len(ticks) > 50, len(ticks)


def test_threads_run_in_parallel(paper_file):
    # Wall time against CPU time: busy threads accumulate CPU time k times faster than wall time
    # on k free cores; the two-thread run is compared with a one-thread run measured just
    # before (a ratio against a baseline of the same moment): with the GIL held or a serial
    # engine the two rates would be equal.  Only on an idle machine: on this shared 2-core
    # machine (load average ~11) both runs get ~0.3 CPU s per wall s whatever their thread
    # count, and test_threads_share_the_work_and_release_the_gil is the check that holds there.
    cores = os.cpu_count() or 1
    if cores < 2:
        pytest.skip("one core")
    if os.getloadavg()[0] > cores - 1.0:
        pytest.skip(f"load average {os.getloadavg()[0]:.1f} on {cores} cores: CPU/wall would measure the others")
    study = bipedmc.Study(paper_file)

    def cpu_per_wall(samples, threads):
        wall0, cpu0 = time.perf_counter(), time.process_time()
        bipedmc.campaign(study, samples=samples, threads=threads, progress=False)
        return (time.process_time() - cpu0) / (time.perf_counter() - wall0)

    one, two = cpu_per_wall(16, 1), cpu_per_wall(32, 2)
    assert two / one > 1.3, f"CPU per wall second: {one:.2f} on 1 thread, {two:.2f} on 2"


def test_ctrl_c_raises_keyboard_interrupt_and_keeps_the_samples(paper_file, tmp_path):
    study = bipedmc.Study(paper_file)
    out = tmp_path / "int.h5"
    sent = []

    def interrupt():
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(1.0, interrupt)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        bipedmc.campaign(study, samples=50000, threads=2, out=out, progress=False)
    latency = time.perf_counter() - sent[0]
    timer.join()
    assert latency < 1.0, f"KeyboardInterrupt {latency:.2f} s after SIGINT"
    kept = bipedmc.load(out)
    assert 0 < kept.done < 50000
    # Python's own SIGINT handler is back.
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    # In memory as well.
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        bipedmc.campaign(study, samples=50000, threads=2, progress=False)
    timer.join()


def test_design_and_tune(paper_file):
    study = bipedmc.Study(paper_file)
    study.design = {"samples": 8, "reference_points": 11, "worst_case_evaluations": 4}
    d = bipedmc.design(study, threads=2)
    assert d.eta.shape == (5,) and d.alpha.shape == (3,) and d.k_min > 0
    assert np.array_equal(d.study.controller.eta, d.eta) and not d.study.controller.alpha_from_epsilon
    study.tune = {"design": "lhs", "gain_sets": 3, "samples": 2, "lambda_scale": [0.5, 2.0]}
    t = bipedmc.tune(study, threads=2, progress=False)
    assert t.scale.shape[1] == 5 and t.objectives.shape == (t.scale.shape[0], len(t.objective_names))
    assert t.samples == 2 and t.computed == t.scale.shape[0] * 2
    if t.recommended >= 0:
        assert t.study is not None


def test_refusals(paper_file, tmp_path):
    study = bipedmc.Study(paper_file)
    out = tmp_path / "c.h5"
    bipedmc.campaign(study, samples=8, out=out, progress=False, search=False)
    with pytest.raises(bipedmc.RefusedError):
        bipedmc.campaign(study, samples=8, out=out, progress=False)
    with pytest.raises(ValueError):
        bipedmc.simulate(study, sample=16)


def test_failures_follow_the_reports_rules(tmp_path):
    # The paper's box on a ground of friction 0.28: about 1 % of the samples slip at t = 0
    # (src/campaign/README.md, "Failures").  The Campaign's values, exceedance and worst apply the
    # report's rule: a closed-loop failure is censored, ranked beyond every value.
    text = paper_text({"samples": "400", "mu_limit": "0.28", "worst_case_starts": "1",
                       "worst_case_evaluations": "4"})
    study = bipedmc.Study.from_toml(text + "\n[implementation]\nground_mu = 0.28\n")
    c = bipedmc.campaign(study, progress=False, search=False)
    assert bipedmc.STATUS_CLASSES[bipedmc.STATUS_NAMES.index("slip")] == "closed_loop"
    assert bipedmc.STATUS_CLASSES[bipedmc.STATUS_NAMES.index("design_unreachable")] == "design"
    slipped = np.flatnonzero(c.status == bipedmc.STATUS_NAMES.index("slip"))
    assert slipped.size > 0
    assert list(np.flatnonzero(c.censored)) == list(slipped)
    v = c.values("mu_required")
    assert np.all(np.isinf(v[slipped])) and np.all(np.isfinite(np.delete(v, slipped)))
    k, n = c.exceedance("mu_required", 0.28)
    r = bipedmc.report(c, search=False).json
    assert (k, n) == (r["mu_exceedance_rate"]["k"], r["mu_exceedance_rate"]["n"])
    assert k >= slipped.size and n == 400
    assert c.worst("mu_required") == slipped[0] == r["metrics"]["mu_required"]["worst_sample"]["index"]
    assert r["metrics"]["mu_required"]["censored"] == slipped.size
    assert r["friction"]["slip"] == slipped.size
    assert r["closed_loop_failure_rate"]["k"] == slipped.size and r["design_failure_rate"]["k"] == 0


def test_verdict_requirements_and_worst_case_are_the_reports(tmp_path):
    # The Campaign's verdict, requirements and stored search are those of `bipedmc report` of the
    # same file (issue #29); a wrong metric name is a KeyError naming the valid ones.
    text = paper_text({"samples": "16", "worst_case_starts": "1", "worst_case_evaluations": "4"})
    text += "\n[requirements]\nmu_available = 0.4\ncontact_kept = true\nyield = 0.5\nconfidence = 0.9\n"
    c = bipedmc.campaign(bipedmc.Study.from_toml(text), out=tmp_path / "c.h5", progress=False)
    r = bipedmc.report(tmp_path / "c.h5").json
    assert c.verdict == r["requirements"]["verdict"]["verdict"] == "pass"
    assert c.requirements["all_met"] == r["requirements"]["all_met"] == 16
    assert set(c.worst_case) == set(r["worst_case_search"])
    for name, w in c.worst_case.items():
        assert w["searched_max"] == r["worst_case_search"][name]["searched_max"]
        assert w["best"]["best_status"] == "ok"
    with pytest.raises(KeyError, match="one of .*mu_required"):
        c.worst("mu_requird")
    with pytest.raises(KeyError, match="stored: .*mu_required"):
        c.worst_case["mu_requird"]
    mem = bipedmc.campaign(bipedmc.Study.from_toml(text), samples=4, progress=False)  # no file, no search
    with pytest.raises(ValueError, match="^the campaign has no searched worst point"):
        mem.replay(worst="mu_required")
    with pytest.raises(ValueError, match="is negative"):
        bipedmc.simulate(bipedmc.Study.from_toml(text), sample=-1)
    with pytest.raises(ValueError, match="column 9 of peak_tau"):
        c.values("peak_tau", column=9)
