#!/usr/bin/python3
"""File fuzzer (issue #31): damaged bipedmc HDF5 files through every reading command, for a
bounded time.

From a small campaign (studies/paper.toml, 24 samples, a stored worst-case search), a
simulation file and a small tune file (studies/paper_tune.toml, 3 gain sets of 4 samples) made
at the start, each mutant is one of these kinds:

  flip          1..8 bits flipped at random offsets
  bytes         20 random bytes overwritten
  truncate      the file cut at a random length
  del_dataset   a random dataset deleted (h5py)
  del_attr      a random attribute of a random object deleted (h5py)
  wrong_type    a random dataset replaced by one of another element type, same shape (h5py)
  wrong_shape   a random dataset replaced by one of other rows or columns (h5py)
  out_of_range  an integer dataset (status codes, sample and corner indices) or an integer
                attribute given values outside its range (h5py)

and is run through every command that reads its kind of file: campaign mutants through
`report`, `search`, `simulate --from`, `compare`, `verify`, `merge` and `campaign --resume`;
simulation mutants through `verify`, `report`, `simulate --from` and `compare`; tune mutants
through `verify`, `tune --resume` and `report`; and, with --python, every campaign mutant of
three and every simulation and tune mutant through the Python module (load; for a campaign also
report, compare, replay; for a simulation its metrics).  `margin` writes no HDF5 file (JSON and
Markdown): there is no margin file to damage.  For every run:

  * no signal (crash, abort), no timeout, exit status in {0, 1, 2, 3, 4}: string attributes
    are fixed-length (issue #31), the files have no global heap left, so no crash is excused;
  * a refusal (2, 3) is one line on stderr (notes aside); Python raises an exception, never dies;
  * an out_of_range or wrong_shape mutant of a per-sample dataset or index is found by `verify`.

Deterministic: mutant i of seed S is drawn from random.Random(f"{S}:{i}"); the seed is printed
first.  The mutants caught are logged by kind (refused by a reader, found by verify, not found),
failing mutants saved under --save.  Exit status 1 when a mutant fails.

Usage: fuzz_files.py --bin BIPEDMC --studies DIR [--seed S] [--budget SECONDS] [--save DIR]
                     [--python BUILD/python] [--only I]
"""

import argparse
import collections
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

KINDS = ["flip", "bytes", "truncate", "del_dataset", "del_attr", "wrong_type", "wrong_shape", "out_of_range"]
# Integer datasets whose values index something (sample, corner, status code).
INDEX_SETS = ("samples/status", "start_sample", "start_corner", "best_status", "start_status", "corners/status")


def objects(f):
    names = []
    f.visititems(lambda name, obj: names.append((name, obj)))
    return names


def datasets(f):
    return [n for n, o in objects(f) if isinstance(o, h5py.Dataset)]


def must_be_found(path):
    """Datasets whose damage by value or shape verify must find."""
    return any(path.endswith(s) for s in INDEX_SETS) or path.startswith("samples/") or path.startswith("metrics/")


def mutate(src, dst, kind, rng):
    """Writes the mutant of src to dst; returns (description, must verify find it)."""
    data = bytearray(open(src, "rb").read())
    if kind in ("flip", "bytes"):
        offs = [rng.randrange(len(data)) for _ in range(rng.randint(1, 8) if kind == "flip" else 20)]
        for o in offs:
            if kind == "flip":
                data[o] ^= 1 << rng.randrange(8)
            else:
                data[o] = rng.randrange(256)
        open(dst, "wb").write(data)
        return ("bits flipped at %s" % offs if kind == "flip" else "20 bytes overwritten"), False
    if kind == "truncate":
        n = rng.randrange(len(data))
        open(dst, "wb").write(data[:n])
        return "cut to %d of %d bytes" % (n, len(data)), True
    shutil.copyfile(src, dst)
    with h5py.File(dst, "r+") as f:
        names = datasets(f)
        if kind == "del_dataset":
            name = rng.choice(names)
            del f[name]
            return "deleted /%s" % name, False
        if kind == "del_attr":
            candidates = [(n, o) for n, o in objects(f) if len(o.attrs)] + [("", f)]
            name, obj = rng.choice(candidates)
            if not len(obj.attrs):
                return "nothing deleted", False
            attr = rng.choice(list(obj.attrs))
            del obj.attrs[attr]
            return "deleted /%s@%s" % (name, attr), False
        if kind in ("wrong_type", "wrong_shape"):
            name = rng.choice(names)
            old = f[name]
            shape, dtype = old.shape, old.dtype
            del f[name]
            if kind == "wrong_type":
                if dtype.kind == "f":
                    new = np.zeros(shape, dtype="i8")
                elif dtype.kind in "iu":
                    new = np.full(shape, 0.5)
                else:
                    new = np.zeros(shape)
                f.create_dataset(name, data=new)
                return "/%s of type %s, not %s" % (name, new.dtype, dtype), False
            rows = max(0, (shape[0] if shape else 1) + rng.choice([-7, -1, 1, 13]))
            new_shape = (rows,) + tuple(shape[1:]) if len(shape) > 0 else (rows,)
            if len(shape) == 2 and rng.random() < 0.5:
                new_shape = (shape[0], shape[1] + rng.choice([-1, 1]))
            f.create_dataset(name, data=np.zeros(new_shape, dtype=dtype if dtype.kind in "fiu" else "f8"))
            return "/%s of shape %s, not %s" % (name, new_shape, shape), must_be_found(name)
        if kind == "out_of_range":
            ints = [n for n in names if f[n].dtype.kind in "iu" and f[n].size > 0]
            value = rng.choice([-2, -7, 9, 17, 63744, 2**40, -(2**62)])
            if ints and rng.random() < 0.7:
                name = rng.choice(ints)
                v = f[name][()]
                flat = v.reshape(-1)
                flat[rng.randrange(flat.size)] = value
                f[name][...] = v
                out_of_any_range = value < -1 or value >= 63744 or ("status" in name and value >= 9)
                return "/%s: a value %d" % (name, value), must_be_found(name) and out_of_any_range
            holders = [(n, o) for n, o in objects(f) + [("", f)]
                       if any(np.asarray(o.attrs[a]).dtype.kind in "iu" for a in o.attrs)]
            if not holders:
                return "nothing changed", False
            name, obj = rng.choice(holders)
            attr = rng.choice([a for a in obj.attrs if np.asarray(obj.attrs[a]).dtype.kind in "iu"])
            obj.attrs[attr] = np.int64(value)
            return "/%s@%s = %d" % (name, attr, value), False
    raise ValueError(kind)


def non_note_lines(text):
    return [l for l in text.splitlines() if l.strip() and "note:" not in l]


class Fuzzer:
    def __init__(self, args, work):
        self.args, self.work = args, work
        self.failures = []
        self.log = collections.defaultdict(collections.Counter)
        self.by_file = collections.Counter()

    def run(self, cmd, timeout=60, env=None):
        try:
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env, cwd=self.work)
            return p.returncode, p.stdout, p.stderr
        except subprocess.TimeoutExpired:
            return "timeout", "", ""

    def fail(self, i, kind, what, why, mutant):
        self.failures.append((i, kind, what, why))
        if self.args.save:
            os.makedirs(self.args.save, exist_ok=True)
            shutil.copyfile(mutant, os.path.join(self.args.save, "mutant_%d_%s.h5" % (i, kind)))

    def commands(self, mutant, good, study, kind):
        b = self.args.bin
        copy = os.path.join(self.work, "copy.h5")
        replay = os.path.join(self.work, "replay.h5")
        if kind == "simulation":
            return [("verify", [b, "verify", mutant], None), ("report", [b, "report", mutant], None),
                    ("simulate --from", [b, "simulate", "--from", mutant, "--sample", "1", "--out", replay], None),
                    ("compare", [b, "compare", good, mutant], None)]
        if kind == "tune":
            return [("verify", [b, "verify", mutant], None), ("report", [b, "report", mutant], None),
                    ("tune --resume", [b, "tune", self.tune_study, "--gain-sets", "3", "--samples", "4",
                                       "--threads", "1", "--quiet", "--resume", "--out", copy], copy)]
        return [
            ("verify", [b, "verify", mutant], None),
            ("report", [b, "report", mutant, "--no-search"], None),
            ("search", [b, "search", copy, "--threads", "1"], copy),
            ("simulate --from", [b, "simulate", "--from", mutant, "--sample", "1", "--out",
                                 os.path.join(self.work, "replay.h5")], None),
            ("compare", [b, "compare", good, mutant], None),
            ("merge", [b, "merge", os.path.join(self.work, "merged.h5"), mutant, "--force", "--no-search"], None),
            ("campaign --resume", [b, "campaign", study, "--samples", "24", "--threads", "1", "--quiet",
                                   "--resume", "--out", copy], copy),
        ]

    def mutant(self, i, source, good, study, file_kind):
        rng = random.Random("%d:%d" % (self.args.seed, i))
        kind = rng.choice(KINDS)
        mutant = os.path.join(self.work, "mutant.h5")
        try:
            what, must_find = mutate(source, mutant, kind, rng)
        except (OSError, KeyError, ValueError, TypeError) as e:  # h5py cannot make it: not a mutant
            self.log[kind]["not made"] += 1
            return
        self.log[kind]["mutants"] += 1
        self.by_file[file_kind] += 1
        refused = found = False
        for name, cmd, copy in self.commands(mutant, good, study, file_kind):
            if copy:
                shutil.copyfile(mutant, copy)
            code, out, err = self.run(cmd)
            if code == "timeout" or not isinstance(code, int) or code < 0 or code not in (0, 1, 2, 3, 4):
                self.fail(i, kind, what, "%s: exit %s\n%s" % (name, code, err[-400:]), mutant)
                continue
            if code in (2, 3) and len(non_note_lines(err)) != 1:
                self.fail(i, kind, what, "%s: exit %d in %d lines\n%s" % (name, code, len(non_note_lines(err)),
                                                                          err[-400:]), mutant)
            if name == "verify":
                found = code in (1, 2)
            elif code in (2, 3):
                refused = True
        # Every campaign mutant of three (the interpreter's start is slow), every other one.
        if self.args.python and (file_kind != "campaign" or i % 3 == 0):
            env = dict(os.environ, PYTHONPATH=self.args.python)
            script = ("import bipedmc, sys\n"
                      "try:\n"
                      "    c = bipedmc.load(sys.argv[1])\n"
                      "    if isinstance(c, bipedmc.Campaign):\n"
                      "        bipedmc.report(c); bipedmc.compare(sys.argv[2], c); c.replay(1)\n"
                      "    else:\n"
                      "        c.metrics\n"
                      "except Exception as e:\n"
                      "    print(type(e).__name__, e, file=sys.stderr); sys.exit(2)\n")
            code, out, err = self.run([sys.executable, "-c", script, mutant, good], env=env)
            if code == "timeout" or code not in (0, 2):
                self.fail(i, kind, what, "python: exit %s\n%s" % (code, err[-400:]), mutant)
            elif code == 2:
                refused = True
        if must_find and not found:
            self.fail(i, kind, what, "verify did not find it", mutant)
        self.log[kind]["found by verify" if found else "refused by a reader" if refused else "not found"] += 1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--studies", required=True)
    ap.add_argument("--seed", type=int, default=int(time.time()) % 100000)
    ap.add_argument("--budget", type=float, default=30)
    ap.add_argument("--save")
    ap.add_argument("--python")
    ap.add_argument("--only", type=int)
    args = ap.parse_args()
    print("file fuzzer seed %d (--seed)" % args.seed, flush=True)
    work = tempfile.mkdtemp(prefix="bipedmc_fuzz_files_")
    try:
        text = open(os.path.join(args.studies, "paper.toml")).read()
        text = text.replace("worst_case_starts = 3", "worst_case_starts = 1")
        text = text.replace("worst_case_evaluations = 200", "worst_case_evaluations = 6")
        text = text.replace("block = 128", "block = 8") if "block = 128" in text else text
        study = os.path.join(work, "paper_small.toml")
        open(study, "w").write(text)
        tune_study = os.path.join(work, "paper_tune.toml")
        shutil.copyfile(os.path.join(args.studies, "paper_tune.toml"), tune_study)
        good = os.path.join(work, "good.h5")
        sim = os.path.join(work, "sim.h5")
        tune = os.path.join(work, "tune.h5")
        for cmd in ([args.bin, "campaign", study, "--samples", "24", "--threads", "1", "--quiet", "--out", good],
                    [args.bin, "simulate", study, "--out", sim],
                    [args.bin, "tune", tune_study, "--gain-sets", "3", "--samples", "4", "--threads", "2",
                     "--quiet", "--out", tune]):
            p = subprocess.run(cmd, capture_output=True, text=True, cwd=work)
            if p.returncode not in (0, 1):
                print("cannot make the input: %s\n%s" % (" ".join(cmd), p.stderr))
                return 1
        fz = Fuzzer(args, work)
        fz.tune_study = tune_study
        t0 = time.time()
        i = 0
        while True:
            if args.only is not None:
                i = args.only
            elif time.time() - t0 > args.budget:
                break
            source, file_kind = (sim, "simulation") if i % 5 == 4 else (tune, "tune") if i % 5 == 3 else \
                (good, "campaign")
            fz.mutant(i, source, good, study, file_kind)
            i += 1
            if args.only is not None:
                break
        print("%d mutants in %.1f s (seed %d)" % (i, time.time() - t0, args.seed))
        for kind in KINDS:
            c = fz.log[kind]
            print("  %-13s %3d mutants: %3d found by verify, %3d refused by a reader only, %3d not found%s" % (
                kind, c["mutants"], c["found by verify"], c["refused by a reader"], c["not found"],
                ", %d not made" % c["not made"] if c["not made"] else ""))
        print("  by file: " + ", ".join("%s %d" % (k, fz.by_file[k]) for k in ("campaign", "simulation", "tune")))
        for i, kind, what, why in fz.failures:
            print("FAIL mutant %d (%s: %s): %s" % (i, kind, what, why))
        return 1 if fz.failures else 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
