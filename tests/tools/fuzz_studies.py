#!/usr/bin/python3
"""Study-file fuzzer (issue #11): random mutations of every file in studies/, run through
`bipedmc simulate` (and, for some, a tiny `bipedmc campaign`), for a bounded time.

Mutations: delete, rename or duplicate a key; change a value's type (string, bool, int, float,
array, inline table); change a number's magnitude (x 10^k, |k| <= 300, sign, zero); NaN / inf;
lengthen or shorten an array; truncate the text; overwrite or insert random bytes (NUL,
invalid UTF-8, control characters).  For every mutant it asserts:

  * exit status in {0, 1, 2, 4} (4: a campaign whose [requirements] yield is inconclusive), no
    signal (crash), no timeout;
  * no NaN in any floating-point dataset of a simulation file; in a campaign file none in the
    perturbations, and none in the metrics of a sample whose status is ok;
  * no temporary file ("<out>.tmp...") left in the output directory;
  * every file that existed before (the mutant, a sentinel output) unchanged, byte for byte.

Deterministic: mutant i of seed S is drawn from random.Random(f"{S}:{i}"), so `--seed S --only i`
reproduces it; the seed is printed first.  Failing mutants are saved under --save (the study
file, the command, the failure) and listed by failure class at the end.  Exit status 1 when a
mutant fails, 0 otherwise.

Usage: fuzz_studies.py --bin BIPEDMC --studies DIR [--seed S] [--budget SECONDS]
                       [--timeout SECONDS] [--save DIR] [--only I] [--campaign-every K]
"""

import argparse
import hashlib
import math
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

try:
    import h5py
    import numpy as np
except ImportError:  # pragma: no cover - Debian's python3-h5py is a dependency of the CI
    h5py = None

KEY_LINE = re.compile(r"^(\s*)([A-Za-z_][A-Za-z0-9_]*)(\s*=\s*)(.*?)(\s*(#.*)?)$")
NUMBER = re.compile(r"(?<![A-Za-z_\"])[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(?![A-Za-z_\"])")

TYPE_VALUES = ['"text"', '""', "true", "false", "0", "-1", "1", "3.5", "[]", "[1, 2]",
               "[1.0, 2.0, 3.0]", "[1, 2, 3, 4, 5, 6]", '["a", "b"]', "{}", "{ start = 1.0 }",
               "1979-05-27", "nan", "inf", "-inf", "9223372036854775807",
               "99999999999999999999", "-9223372036854775808", "1e309", "5e-324"]
SPECIALS = ["nan", "+nan", "-nan", "inf", "+inf", "-inf", "0", "-0.0", "1e308", "-1e308", "1e-308",
            "1e300", "1e-300", "2147483648", "9223372036854775807"]


def key_lines(lines):
    return [k for k, line in enumerate(lines) if KEY_LINE.match(line) and not line.lstrip().startswith("#")]


def mutate(text, rng, log):
    """One mutation of `text`; appends its description to `log`."""
    lines = text.split("\n")
    keys = key_lines(lines)
    kind = rng.choice(["delete", "rename", "duplicate", "type", "magnitude", "special", "array",
                       "truncate", "bytes", "insert_bytes", "section", "number"])
    if kind in ("delete", "rename", "duplicate", "type", "array") and not keys:
        kind = "bytes"
    if kind == "delete":
        k = rng.choice(keys)
        log.append(f"delete line {k + 1}: {lines[k].strip()}")
        del lines[k]
    elif kind == "rename":
        k = rng.choice(keys)
        m = KEY_LINE.match(lines[k])
        name = m.group(2)
        new = rng.choice([name + "x", name[:-1] or "x", name.upper(), "unknown_key", name[::-1]])
        lines[k] = m.group(1) + new + m.group(3) + m.group(4)
        log.append(f"rename key {name} -> {new} (line {k + 1})")
    elif kind == "duplicate":
        k = rng.choice(keys)
        lines.insert(k + 1, lines[k])
        log.append(f"duplicate line {k + 1}: {lines[k].strip()}")
    elif kind == "type":
        k = rng.choice(keys)
        m = KEY_LINE.match(lines[k])
        value = rng.choice(TYPE_VALUES)
        lines[k] = m.group(1) + m.group(2) + m.group(3) + value
        log.append(f"{m.group(2)} = {value} (line {k + 1})")
    elif kind in ("magnitude", "special", "number"):
        spots = [(k, n) for k, line in enumerate(lines) if not line.lstrip().startswith("#")
                 for n in NUMBER.finditer(line.split("#")[0])]
        if not spots:
            log.append("no number to change")
            return text
        k, n = rng.choice(spots)
        old = n.group(0)
        if kind == "special":
            new = rng.choice(SPECIALS)
        elif kind == "magnitude":
            try:
                value = float(old)
            except ValueError:
                value = 1.0
            e = rng.choice([-300, -100, -30, -12, -6, -3, -1, 1, 3, 6, 12, 30, 100, 300])
            factor = rng.choice([1, -1]) * 10.0 ** e
            new = repr(value * factor if value != 0 else factor)
        else:
            new = rng.choice(["0", "-" + old.lstrip("+-"), old + "0", old + "e5", str(rng.randint(-10, 10 ** 6))])
        lines[k] = lines[k][: n.start()] + new + lines[k][n.end():]
        log.append(f"number {old} -> {new} (line {k + 1}: {lines[k].strip()})")
    elif kind == "array":
        arrays = [k for k in keys if "[" in KEY_LINE.match(lines[k]).group(4)]
        if not arrays:
            log.append("no array")
            return text
        k = rng.choice(arrays)
        m = KEY_LINE.match(lines[k])
        value = m.group(4)
        if rng.random() < 0.5:
            new = value.replace("]", ", 1.0]", 1)
        else:
            new = re.sub(r",[^,\]]*\]", "]", value, count=1)
        lines[k] = m.group(1) + m.group(2) + m.group(3) + new
        log.append(f"array {m.group(2)} = {new} (line {k + 1})")
    elif kind == "section":
        headers = [k for k, line in enumerate(lines) if line.startswith("[")]
        if not headers:
            log.append("no section")
            return text
        k = rng.choice(headers)
        new = rng.choice(["[unknown]", "[study]", "[[campaign]]", "[", lines[k] + "x", ""])
        log.append(f"section line {k + 1}: {lines[k]} -> {new}")
        lines[k] = new
    elif kind == "truncate":
        cut = rng.randrange(0, max(1, len(text)))
        log.append(f"truncate at byte {cut} of {len(text)}")
        return text[:cut]
    else:
        data = bytearray(text.encode("utf-8", "surrogateescape"))
        count = rng.randint(1, 8)
        for _ in range(count):
            b = rng.choice([0, 0xFF, 0xC3, 0x80, 0x7F, 0x0D, 0x0A, 0x22, 0x5B, 0x3D, rng.randrange(256)])
            at = rng.randrange(0, len(data) + 1)
            if kind == "bytes" and at < len(data):
                data[at] = b
            else:
                data.insert(at, b)
        log.append(f"{kind}: {count} random bytes")
        return data.decode("utf-8", "surrogateescape")
    return "\n".join(lines)


def files_digest(directory):
    out = {}
    for name in sorted(os.listdir(directory)):
        p = os.path.join(directory, name)
        if os.path.isfile(p):
            with open(p, "rb") as f:
                out[name] = hashlib.sha256(f.read()).hexdigest()
    return out


def documents_nan(dataset):
    """A dataset whose description says when it holds NaN (e.g. failure_time, "NaN when ok")."""
    d = dataset.attrs.get("description", "")
    if isinstance(d, bytes):
        d = d.decode("utf-8", "replace")
    return "NaN" in str(d)


def nan_problems(path, kind):
    """Datasets of the output file holding NaN where none may be."""
    if h5py is None:
        return []
    problems = []
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        return [f"output {os.path.basename(path)} is not readable HDF5: {e}"]
    with f:
        if kind == "simulate":
            def visit(name, obj):
                if isinstance(obj, h5py.Dataset) and obj.dtype.kind == "f" and not documents_nan(obj):
                    a = obj[()]
                    bad = np.isnan(a)
                    if np.any(bad):
                        problems.append(f"NaN in /{name} ({int(np.count_nonzero(bad))} of {a.size})")
            f.visititems(visit)
        else:
            for name in ("samples/perturbation", "samples/initial_error"):
                if name in f and np.any(np.isnan(f[name][()])):
                    problems.append(f"NaN in /{name}")
            if "samples/status" in f and "metrics" in f:
                status = f["samples/status"][()]
                ok = status == 0
                for name, d in f["metrics"].items():
                    if documents_nan(d):
                        continue
                    a = d[()]
                    rows = a[ok] if a.shape[:1] == status.shape else a
                    if np.any(np.isnan(rows)):
                        problems.append(f"NaN in /metrics/{name} of a sample with status ok")
    return problems


def run_mutant(args, index, bases, work):
    rng = random.Random(f"{args.seed}:{index}")
    base_name = bases[index % len(bases)]
    with open(os.path.join(args.studies, base_name), encoding="utf-8", errors="surrogateescape") as f:
        text = f.read()
    log = [f"base {base_name}"]
    for _ in range(rng.choice([1, 1, 1, 2, 3])):
        text = mutate(text, rng, log)
    campaign = args.campaign_every > 0 and index % args.campaign_every == args.campaign_every - 1
    d = os.path.join(work, f"m{index}")
    os.makedirs(d)
    study = os.path.join(d, "study.toml")
    with open(study, "w", encoding="utf-8", errors="surrogateescape") as f:
        f.write(text)
    with open(os.path.join(d, "existing.h5"), "wb") as f:
        f.write(b"an existing output that no run may touch\n")
    before = files_digest(d)
    out = os.path.join(d, "out.h5")
    if campaign:
        cmd = [args.bin, "campaign", study, "--samples", "2", "--threads", "1", "--no-search", "--quiet",
               "--out", out]
    else:
        cmd = [args.bin, "simulate", study, "--out", out]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    failures = []
    t0 = time.monotonic()
    try:
        p = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, timeout=args.timeout, env=env)
        rc, stderr = p.returncode, p.stderr.decode("utf-8", "replace")
    except subprocess.TimeoutExpired as e:
        rc, stderr = None, (e.stderr or b"").decode("utf-8", "replace")
        failures.append(("timeout", f"no exit within {args.timeout} s"))
    elapsed = time.monotonic() - t0
    if rc is not None:
        if rc < 0:
            failures.append(("crash", f"killed by signal {-rc} ({signal.Signals(-rc).name})"))
        elif rc not in (0, 1, 2, 4):
            failures.append((f"exit {rc}", stderr.strip().splitlines()[-1] if stderr.strip() else ""))
        elif rc == 2:
            errors = [line for line in stderr.splitlines() if line.strip() and "note:" not in line]
            if len(errors) != 1:
                failures.append(("not one line", f"exit 2 with {len(errors)} lines on stderr"))
    after = files_digest(d)
    for name, digest in before.items():
        if after.get(name) != digest:
            failures.append(("changed", f"{name} was changed or removed"))
    for name in after:
        if ".tmp" in name:
            failures.append(("tmp left", name))
    if os.path.exists(out) and rc is not None and rc >= 0:
        for problem in nan_problems(out, "campaign" if campaign else "simulate"):
            failures.append(("nan", problem))
    return {"index": index, "cmd": cmd, "log": log, "text": text, "rc": rc, "stderr": stderr,
            "failures": failures, "elapsed": elapsed, "dir": d}


def save(args, result):
    os.makedirs(args.save, exist_ok=True)
    stem = os.path.join(args.save, f"seed{args.seed}_mutant{result['index']}")
    with open(stem + ".toml", "w", encoding="utf-8", errors="surrogateescape") as f:
        f.write(result["text"])
    with open(stem + ".txt", "w", encoding="utf-8", errors="replace") as f:
        f.write(f"reproduce: {sys.argv[0]} --bin BIPEDMC --studies STUDIES --seed {args.seed} "
                f"--only {result['index']}\n")
        f.write("command: " + " ".join(result["cmd"][:1] + [result["cmd"][1]]) + " " + stem + ".toml ...\n")
        f.write("mutations: " + "; ".join(result["log"]) + "\n")
        f.write(f"exit status: {result['rc']}\n")
        for cls, what in result["failures"]:
            f.write(f"failure [{cls}]: {what}\n")
        f.write("stderr:\n" + result["stderr"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--studies", required=True)
    ap.add_argument("--seed", type=int, default=int(os.environ.get("BIPEDMC_FUZZ_SEED", "20261215")))
    ap.add_argument("--budget", type=float, default=60.0, help="seconds of mutants in all")
    ap.add_argument("--timeout", type=float, default=30.0, help="seconds per run")
    ap.add_argument("--save", default=os.path.join(tempfile.gettempdir(), "bipedmc_fuzz_failures"))
    ap.add_argument("--only", type=int, default=None, help="run mutant I alone")
    ap.add_argument("--first", type=int, default=0, help="index of the first mutant")
    ap.add_argument("--campaign-every", type=int, default=4, help="every K-th mutant runs a campaign")
    ap.add_argument("--keep", action="store_true", help="keep the work directory")
    ap.add_argument("--xfail", default="",
                    help="comma-separated failure classes reported but not failing (known, open)")
    args = ap.parse_args()
    bases = sorted(n for n in os.listdir(args.studies) if n.endswith(".toml"))
    print(f"fuzz_studies: seed {args.seed}, budget {args.budget} s, {len(bases)} studies "
          f"({', '.join(bases)}), h5py {'yes' if h5py else 'no: NaN checks off'}", flush=True)
    work = tempfile.mkdtemp(prefix="bipedmc_fuzz_")
    classes = {}
    count = 0
    statuses = {}
    t0 = time.monotonic()
    try:
        index = args.only if args.only is not None else args.first
        while True:
            if args.only is None and time.monotonic() - t0 > args.budget:
                break
            r = run_mutant(args, index, bases, work)
            count += 1
            statuses[r["rc"]] = statuses.get(r["rc"], 0) + 1
            if r["failures"]:
                save(args, r)
                for cls, what in r["failures"]:
                    classes.setdefault(cls, []).append((index, what))
                print(f"FAIL mutant {index} ({'; '.join(r['log'])}): " +
                      "; ".join(f"[{c}] {w}" for c, w in r["failures"]), flush=True)
            if not args.keep:
                shutil.rmtree(r["dir"], ignore_errors=True)
            if args.only is not None:
                break
            index += 1
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    print(f"fuzz_studies: {count} mutants in {time.monotonic() - t0:.1f} s, exit statuses " +
          ", ".join(f"{k}: {v}" for k, v in sorted(statuses.items(), key=lambda kv: str(kv[0]))))
    xfail = {c.strip() for c in args.xfail.split(",") if c.strip()}
    if classes:
        print(f"fuzz_studies: failing mutants saved in {args.save}")
        for cls, hits in sorted(classes.items()):
            tag = " (known, open: not failing this run)" if cls in xfail else ""
            print(f"  [{cls}] {len(hits)} mutant(s){tag}, e.g. {hits[0][0]}: {hits[0][1]}")
    hard = sorted(set(classes) - xfail)
    if hard:
        print("fuzz_studies: FAILED: " + ", ".join(hard))
        return 1
    print("fuzz_studies: no failure" + (" outside the known classes" if classes else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
