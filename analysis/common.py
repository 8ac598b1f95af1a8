#!/usr/bin/python3
"""Shared helpers for the bipedmc analysis scripts.

Reading `bipedmc` HDF5 files (attributes, datasets with their units and column
names), masking non-finite values (+inf friction ratios when a normal force is
<= 0), output naming, JSON that never contains bare inf/NaN, and a plain-text
table for stdout.  The statuses of a campaign and what they mean for a statistic
(issue #27, src/campaign/README.md "Failures") are decided here and only here:
`status_classes` (the `classes` attribute, or the fallback from the names for
older files), `read_statuses`, `censored_values` (closed-loop failures ranked
beyond every ok value, design failures and pending samples in no statistic),
`exceedance`, `censored_quantile` ("> v") and `worst_of`.  Plotting scripts import this module *before* pyplot so that
the non-interactive Agg backend is always selected.

Interpreter: Debian's /usr/bin/python3 (python3-h5py, python3-numpy,
python3-matplotlib).  A pyenv `python3` earlier on PATH may lack h5py.
"""

from __future__ import annotations

import json
import math
import os
import sys
from dataclasses import dataclass, field
from typing import Any, Iterable, Optional, Sequence

try:
    import matplotlib

    matplotlib.use("Agg")  # before any pyplot import; no display needed
    import numpy as np
    import h5py
except ImportError as exc:  # pragma: no cover - depends on the interpreter
    sys.exit(
        "error: %s lacks a required module (%s).\n"
        "Run the analysis scripts with Debian's interpreter: /usr/bin/python3 "
        "(apt-get install python3-h5py python3-numpy python3-matplotlib)."
        % (sys.executable, exc)
    )


# --------------------------------------------------------------------------
# Names and units of the simulate layout (src/sim/simulation_result.hpp).
# Used when a dataset carries no `units` / `columns` attribute of its own.
# --------------------------------------------------------------------------

LINK_NAMES = ("rear_shank", "rear_thigh", "torso", "front_thigh", "front_shank")
COORD_NAMES = ("x_h", "y_h", "theta_3")
ACTUATOR_NAMES = ("rear_ankle", "rear_knee", "rear_hip", "front_hip", "front_knee", "front_ankle")
GRF_NAMES = ("F_x", "F_y")

DEFAULT_UNITS = {
    "t": "s",
    "theta": "rad",
    "theta_dot": "rad/s",
    "theta_ddot": "rad/s^2",
    "T": "N m",
    "tau": "N m",
    "p": ("m", "m", "rad"),
    "p_dot": ("m/s", "m/s", "rad/s"),
    "p_ref": ("m", "m", "rad"),
    "p_dot_ref": ("m/s", "m/s", "rad/s"),
    "e": ("m", "m", "rad"),
    "s": "",
    "lambda": "N",
    "grf_rear": "N",
    "grf_front": "N",
    "mu_required": "1",
    "l": "m",
    "d": "m",
    "m": "kg",
    "I": "kg m^2",
}

DEFAULT_COLUMNS = {
    "theta": LINK_NAMES,
    "theta_dot": LINK_NAMES,
    "theta_ddot": LINK_NAMES,
    "T": LINK_NAMES,
    "tau": ACTUATOR_NAMES,
    "p": COORD_NAMES,
    "p_dot": COORD_NAMES,
    "p_ref": COORD_NAMES,
    "p_dot_ref": COORD_NAMES,
    "e": COORD_NAMES,
    "s": COORD_NAMES,
    "lambda": GRF_NAMES,
    "grf_rear": GRF_NAMES,
    "grf_front": GRF_NAMES,
    "l": LINK_NAMES,
    "d": LINK_NAMES,
    "m": LINK_NAMES,
    "I": LINK_NAMES,
}


class AnalysisError(RuntimeError):
    """A file that cannot be analysed (missing dataset, wrong shape, ...)."""


# --------------------------------------------------------------------------
# Files and attributes
# --------------------------------------------------------------------------

def open_h5(path: str) -> "h5py.File":
    """Open an HDF5 file read-only with a readable error message."""
    if not os.path.isfile(path):
        raise AnalysisError("no such file: %s" % path)
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        raise AnalysisError("cannot open %s as HDF5: %s" % (path, exc)) from exc


def _to_python(value: Any) -> Any:
    """h5py attribute value -> plain Python (str, float, int, list)."""
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray):
        if value.shape == () or value.size == 1 and value.ndim <= 1:
            return _to_python(value.reshape(-1)[0] if value.ndim else value[()])
        return [_to_python(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_to_python(v) for v in value]
    return value


def read_attr(obj: Any, name: str, default: Any = None) -> Any:
    """Attribute `name` of a file/group/dataset as plain Python, or `default`."""
    if name not in obj.attrs:
        return default
    return _to_python(obj.attrs[name])


def study_name(f: "h5py.File", fallback: Optional[str] = None) -> str:
    """Root attribute `study_name` (falls back to `name`, then the file stem)."""
    for key in ("study_name", "name"):
        value = read_attr(f, key)
        if value not in (None, ""):
            return str(value)
    if fallback is not None:
        return fallback
    return os.path.splitext(os.path.basename(f.filename))[0]


@dataclass
class Dataset:
    """A dataset read into memory with its metadata."""

    path: str
    data: np.ndarray
    units: Any = ""  # str for all columns, or a tuple with one unit per column
    columns: Sequence[str] = field(default_factory=tuple)

    def unit(self, column: int = 0) -> str:
        if isinstance(self.units, (list, tuple)):
            return str(self.units[column]) if column < len(self.units) else ""
        return str(self.units)

    def column(self, name_or_index: Any) -> np.ndarray:
        if isinstance(name_or_index, str):
            name_or_index = list(self.columns).index(name_or_index)
        return self.data[:, name_or_index]


def has_dataset(f: "h5py.File", path: str) -> bool:
    return path in f and isinstance(f[path], h5py.Dataset)


def read_dataset(
    f: "h5py.File",
    path: str,
    ndim: Optional[int] = None,
    ncols: Optional[int] = None,
    nrows: Optional[int] = None,
) -> Dataset:
    """Read `path` as float64 with units and column names.

    Units come from the dataset's `units` (or `unit`) attribute, else from
    DEFAULT_UNITS keyed by the last path component; likewise `columns`.
    `ndim`, `ncols`, `nrows` are checked when given (a 1-D dataset is
    accepted for ndim=2, ncols=1 and reshaped to N x 1).
    """
    if not has_dataset(f, path):
        raise AnalysisError("%s: dataset %s is missing" % (f.filename, path))
    dset = f[path]
    data = np.asarray(dset[()], dtype=float)
    key = path.rstrip("/").split("/")[-1]
    if ndim == 2 and data.ndim == 1 and ncols == 1:
        data = data.reshape(-1, 1)
    if ndim is not None and data.ndim != ndim:
        raise AnalysisError("%s: %s has shape %s, expected %d-D" % (f.filename, path, data.shape, ndim))
    if ncols is not None and (data.ndim < 2 or data.shape[1] != ncols):
        raise AnalysisError("%s: %s has shape %s, expected %d columns" % (f.filename, path, data.shape, ncols))
    if nrows is not None and data.shape[0] != nrows:
        raise AnalysisError("%s: %s has %d rows, expected %d (rows of /trajectory/t)"
                            % (f.filename, path, data.shape[0], nrows))
    units = read_attr(dset, "units", read_attr(dset, "unit", DEFAULT_UNITS.get(key, "")))
    if isinstance(units, list):
        units = tuple(units)
    elif isinstance(units, str) and "," in units:
        # the writer lists per-column units comma-separated, e.g. "m, m, rad"
        units = tuple(u.strip() for u in units.split(","))
    columns = read_attr(dset, "columns", DEFAULT_COLUMNS.get(key, ()))
    if isinstance(columns, str):
        columns = tuple(c.strip() for c in columns.split(","))
    return Dataset(path=path, data=data, units=units, columns=tuple(columns))


# --------------------------------------------------------------------------
# Non-finite values
# --------------------------------------------------------------------------

def mask_nonfinite(values: np.ndarray) -> np.ma.MaskedArray:
    """Masked array hiding +-inf and NaN (matplotlib leaves gaps there)."""
    values = np.asarray(values, dtype=float)
    return np.ma.masked_invalid(values)


def count_nonfinite(values: np.ndarray) -> int:
    return int(np.count_nonzero(~np.isfinite(np.asarray(values, dtype=float))))


def finite_max(values: np.ndarray) -> Optional[float]:
    """Largest finite value, or None if there is none."""
    values = np.asarray(values, dtype=float)
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else None


def finite_min(values: np.ndarray) -> Optional[float]:
    values = np.asarray(values, dtype=float)
    finite = values[np.isfinite(values)]
    return float(finite.min()) if finite.size else None


def argmax_abs(values: np.ndarray) -> Optional[int]:
    """Index of the largest finite |value|, or None."""
    a = np.abs(np.asarray(values, dtype=float))
    a = np.where(np.isfinite(a), a, -np.inf)
    if a.size == 0 or not np.isfinite(a.max()):
        return None
    return int(np.argmax(a))


def friction_ratio(grf: np.ndarray) -> np.ndarray:
    """|F_x| / F_y per row of an N x 2 force, +inf where F_y <= 0 (as the C++ tool)."""
    fx, fy = grf[:, 0], grf[:, 1]
    out = np.full(fx.shape, np.inf)
    ok = fy > 0
    out[ok] = np.abs(fx[ok]) / fy[ok]
    return out


def true_runs(mask: np.ndarray) -> list:
    """[(first, last)] index ranges where a boolean array is True."""
    runs, start = [], None
    for i, m in enumerate(np.asarray(mask, dtype=bool)):
        if m and start is None:
            start = i
        elif not m and start is not None:
            runs.append((start, i - 1))
            start = None
    if start is not None:
        runs.append((start, len(mask) - 1))
    return runs


# --------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------

def output_base(input_path: str, outdir: Optional[str], prefix: Optional[str]) -> str:
    """DIR/NAME without suffix: DIR defaults to the input's directory, NAME to its stem."""
    outdir = outdir if outdir else (os.path.dirname(os.path.abspath(input_path)))
    prefix = prefix if prefix else os.path.splitext(os.path.basename(input_path))[0]
    os.makedirs(outdir, exist_ok=True)
    return os.path.join(outdir, prefix)


def save_figure(fig: Any, path: str, dpi: int = 150) -> str:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def json_safe(value: Any) -> Any:
    """Recursively replace inf/NaN by strings "inf"/"-inf"/"nan" and numpy by Python."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return [json_safe(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def write_json(path: str, payload: Any) -> str:
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(json_safe(payload), fh, indent=2, allow_nan=False)
        fh.write("\n")
    return path


def format_table(rows: Iterable[Sequence[Any]], header: Optional[Sequence[str]] = None) -> str:
    """Plain left/right aligned text table (numbers right-aligned)."""
    rows = [[("" if c is None else str(c)) for c in r] for r in rows]
    if header is not None:
        rows = [list(header)] + rows
    if not rows:
        return ""
    widths = [max(len(r[i]) if i < len(r) else 0 for r in rows) for i in range(max(len(r) for r in rows))]

    def is_num(s: str) -> bool:
        try:
            float(s)
            return True
        except ValueError:
            return False

    lines = []
    for n, r in enumerate(rows):
        cells = []
        for i, w in enumerate(widths):
            c = r[i] if i < len(r) else ""
            cells.append(c.rjust(w) if is_num(c) else c.ljust(w))
        lines.append("  ".join(cells).rstrip())
        if header is not None and n == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def fmt(value: Optional[float], digits: int = 4) -> str:
    """Number for a table: `digits` significant digits, 'inf', or '-'."""
    if value is None:
        return "-"
    if not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return "%.*g" % (digits, value)


# --------------------------------------------------------------------------
# Rank statistics and empirical distributions (campaign plots)
# --------------------------------------------------------------------------

def midranks(values: np.ndarray) -> np.ndarray:
    """1-based ranks with ties averaged (a run of t equal values at sorted positions
    a+1 ... a+t all get a + (t + 1)/2), as src/campaign/statistics `ranks`.
    +inf sorts last; the input must not contain NaN."""
    x = np.asarray(values, dtype=float).reshape(-1)
    order = np.argsort(x, kind="mergesort")
    xs = x[order]
    if x.size == 0:
        return np.empty(0)
    # runs of equal values: run r spans sorted positions first[r] ... last[r] (0-based), and
    # every member gets the mean of the 1-based positions, (first + 1 + last + 1) / 2
    new_run = np.empty(x.size, dtype=bool)
    new_run[0] = True
    np.not_equal(xs[1:], xs[:-1], out=new_run[1:])
    first = np.flatnonzero(new_run)
    last = np.append(first[1:], x.size) - 1
    run = np.cumsum(new_run) - 1
    ranks = np.empty(x.size, dtype=float)
    ranks[order] = 0.5 * (first[run] + last[run] + 2)
    return ranks


def pearson(x: np.ndarray, y: np.ndarray) -> float:
    """Pearson correlation of two finite vectors; NaN if either is constant."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    y = np.asarray(y, dtype=float) - np.mean(y)
    sxx, syy = float(np.dot(x, x)), float(np.dot(y, y))
    if sxx <= 0.0 or syy <= 0.0:
        return float("nan")
    return float(np.dot(x, y) / math.sqrt(sxx * syy))


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman rank correlation: Pearson correlation of the mid-ranks (NaN if a side
    is constant or fewer than 3 pairs).  Pairs with a NaN on either side are dropped;
    +inf is a valid (largest) value."""
    x = np.asarray(x, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(-1)
    keep = ~(np.isnan(x) | np.isnan(y))
    if np.count_nonzero(keep) < 3:
        return float("nan")
    return pearson(midranks(x[keep]), midranks(y[keep]))


def prcc(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Partial rank correlation of each column of X (n x k) with y (n): with R the
    correlation matrix of the mid-ranks of (X, y) and P = R^-1,
    PRCC_j = -P_jy / sqrt(P_jj P_yy).  All NaN when n <= k + 2, a column is constant
    or R is singular.  Rows with a NaN are dropped."""
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float).reshape(-1)
    k = X.shape[1]
    out = np.full(k, np.nan)
    keep = ~(np.isnan(y) | np.isnan(X).any(axis=1))
    X, y = X[keep], y[keep]
    n = y.size
    if n <= k + 2:
        return out
    R = np.column_stack([midranks(X[:, j]) for j in range(k)] + [midranks(y)])
    R = R - R.mean(axis=0)
    scale = np.sqrt((R * R).sum(axis=0))
    if np.any(scale <= 0.0):
        return out
    C = (R.T @ R) / np.outer(scale, scale)
    if np.linalg.cond(C) > 1e12:
        return out
    P = np.linalg.inv(C)
    out[:] = -P[:k, k] / np.sqrt(P.diagonal()[:k] * P[k, k])
    return out


def ecdf(values: np.ndarray) -> tuple:
    """(sorted values, F) of the empirical CDF with F_i = i / n, NaN dropped;
    +inf is kept in n, so the curve over the finite values ends below 1."""
    x = np.sort(np.asarray(values, dtype=float).reshape(-1))
    x = x[~np.isnan(x)]
    n = x.size
    return x, (np.arange(1, n + 1) / n if n else np.zeros(0))


def milli(ds: "Dataset", column: int):
    """Column `column` of `ds` in milli-units when it is stored in m or rad: (values, unit label)."""
    unit = ds.unit(column)
    values = ds.data[:, column]
    if unit in ("m", "rad"):
        return values * 1e3, "m" + unit
    return values, unit  # already mm / mrad, or unknown: plot as stored


# --------------------------------------------------------------------------
# Sample statuses and failures (src/campaign/README.md, "Failures (issue #27)")
# --------------------------------------------------------------------------

#: Status names by code (src/sim/simulation_result.hpp), used when /samples/status has no `codes`.
STATUS_NAMES = ("ok", "unreachable", "singular", "integration_failed", "contact_lost", "design_infeasible",
                "numerical", "slip", "design_unreachable")
#: The classes of a status: the sample ended ok, the offline design gave no controller (nothing
#: was simulated), or the controller ran and the closed loop failed (a censored observation).
FAILURE_CLASSES = ("ok", "design", "closed_loop")
#: The design failures, by name: how a file without the `classes` attribute is classified.
DESIGN_FAILURE_NAMES = ("design_infeasible", "design_unreachable")


def status_classes(codes: Sequence[str], classes: Optional[Sequence[str]] = None, where: str = "") -> list:
    """The class ("ok", "design" or "closed_loop") of every status code.

    `classes` is the attribute `classes` of a status dataset (one entry per code); a file
    written before issue #27 has none, and the classes then follow from the names: ok -> ok,
    design_infeasible and design_unreachable -> design, every other status -> closed_loop.
    This is the one place of the analysis scripts that decides what a status means."""
    codes = [str(c) for c in codes]
    if classes is None:
        return ["ok" if c == "ok" else "design" if c in DESIGN_FAILURE_NAMES else "closed_loop" for c in codes]
    if isinstance(classes, str):
        classes = [c.strip() for c in classes.split(",")]
    classes = [str(c) for c in classes]
    prefix = (where + ": ") if where else ""
    if len(classes) != len(codes):
        raise AnalysisError("%sattribute `classes` has %d entries for %d status codes" % (prefix, len(classes), len(codes)))
    bad = sorted(set(classes) - set(FAILURE_CLASSES))
    if bad:
        raise AnalysisError("%sattribute `classes` has unknown class(es) %s (expected %s)"
                            % (prefix, ", ".join(bad), ", ".join(FAILURE_CLASSES)))
    return classes


@dataclass
class Statuses:
    """The status of every sample with the names and classes of the codes.

    `status` is -1 for a pending sample, else an index into `codes`; `classes[c]` is the class
    of code c (`status_classes`).  The masks split the samples into the ones that ended ok,
    the closed-loop failures (censored observations: ranked beyond every ok value), the design
    failures ("no controller": in no statistic) and the pending ones (in no statistic)."""

    status: np.ndarray
    codes: Sequence[str]
    classes: Sequence[str]
    classes_stored: bool = True  # False: derived from the names (a file older than issue #27)

    def __post_init__(self) -> None:
        self.status = np.asarray(self.status, dtype=int).reshape(-1)
        self.codes = [str(c) for c in self.codes]
        self.classes = [str(c) for c in self.classes]
        bad = (self.status < -1) | (self.status >= len(self.codes))
        if bad.any():
            raise AnalysisError("status code %d is neither -1 (pending) nor one of the %d codes (%s)"
                                % (int(self.status[bad][0]), len(self.codes), ", ".join(self.codes)))
        lookup = np.array(list(self.classes) + ["pending"], dtype=object)
        self.sample_class = lookup[np.where(self.status < 0, len(self.classes), self.status)]

    @property
    def n(self) -> int:
        return int(self.status.size)

    @property
    def ok(self) -> np.ndarray:
        return self.sample_class == "ok"

    @property
    def closed_loop(self) -> np.ndarray:
        """The controller ran and failed (slip, contact_lost, ...): censored observations."""
        return self.sample_class == "closed_loop"

    @property
    def design(self) -> np.ndarray:
        """The design gave no controller: nothing was simulated."""
        return self.sample_class == "design"

    @property
    def pending(self) -> np.ndarray:
        return self.sample_class == "pending"

    @property
    def with_controller(self) -> np.ndarray:
        """ok or a closed-loop failure: the samples every statistic is over."""
        return self.ok | self.closed_loop

    def name(self, code: int) -> str:
        return "pending" if code == -1 else self.codes[code]

    def counts(self) -> dict:
        """{status name: count} in code order, then `pending` when any sample is."""
        out = {name: int(np.count_nonzero(self.status == c)) for c, name in enumerate(self.codes)}
        pending = int(np.count_nonzero(self.pending))
        if pending:
            out["pending"] = pending
        return out

    def class_counts(self) -> dict:
        """{"ok", "closed_loop", "design", "pending", "with_controller", "done": count}."""
        out = {k: int(np.count_nonzero(self.sample_class == k)) for k in FAILURE_CLASSES + ("pending",)}
        out["with_controller"] = out["ok"] + out["closed_loop"]
        out["done"] = self.n - out["pending"]
        return out

    def counts_of_class(self, klass: str) -> dict:
        """{status name: count} of the codes of one class that some sample has."""
        return {name: int(np.count_nonzero(self.status == c)) for c, name in enumerate(self.codes)
                if self.classes[c] == klass and np.any(self.status == c)}

    def first_failure(self) -> Optional[int]:
        """Index of the first closed-loop failure (the report's worst sample when any failed)."""
        idx = np.flatnonzero(self.closed_loop)
        return int(idx[0]) if idx.size else None


def read_statuses(f: "h5py.File", path: str = "/samples/status", default_codes: Sequence[str] = STATUS_NAMES) -> Statuses:
    """The status dataset `path` with its attributes `codes` and `classes` (the classes derived
    from the names when the file has none: `status_classes`)."""
    if not has_dataset(f, path):
        raise AnalysisError("%s: dataset %s is missing (not a `bipedmc campaign` file?)" % (f.filename, path))
    dset = f[path]
    codes = read_attr(dset, "codes", list(default_codes))
    if isinstance(codes, str):
        codes = [c.strip() for c in codes.split(",")]
    stored = read_attr(dset, "classes")
    classes = status_classes(codes, stored, where="%s: %s" % (f.filename, path))
    try:
        return Statuses(np.asarray(dset[()]).reshape(-1), codes, classes, classes_stored=stored is not None)
    except AnalysisError as exc:
        raise AnalysisError("%s: %s: %s" % (f.filename, path, exc)) from exc


def censored_values(values: np.ndarray, st: Statuses, low_is_bad: bool = False) -> np.ndarray:
    """A metric as the statistics rank it: the stored value of the samples that ended ok, +inf
    (-inf when `low_is_bad`) for every closed-loop failure (censored: beyond every ok value,
    whatever its stored value up to the failure), NaN for design failures and pending samples
    (they enter no statistic).  An ok sample without a value (NaN) stays NaN."""
    values = np.asarray(values, dtype=float).reshape(-1)
    if values.size != st.n:
        raise AnalysisError("%d values for %d samples" % (values.size, st.n))
    out = np.where(st.ok, values, np.nan)
    return np.where(st.closed_loop, -np.inf if low_is_bad else np.inf, out)


def exceedance(ranked: np.ndarray, limit: float, low_is_bad: bool = False) -> tuple:
    """(k, n): of the n samples with a value in `ranked` (`censored_values`: the samples with a
    controller), k beyond `limit` (above it; below it with `low_is_bad`) -- every closed-loop
    failure is one of them."""
    ranked = np.asarray(ranked, dtype=float)
    has = ~np.isnan(ranked)
    beyond = (ranked < limit) if low_is_bad else (ranked > limit)
    return int(np.count_nonzero(beyond & has)), int(np.count_nonzero(has))


def order_statistic(values: np.ndarray, p: float) -> Optional[float]:
    """Empirical p-quantile X_(r), r = ceil(p n) in [1, n] (as src/uq/statistics `quantile`),
    NaN dropped, +-inf kept (they sort to the ends); None when no value is left."""
    x = np.sort(np.asarray(values, dtype=float).reshape(-1))
    x = x[~np.isnan(x)]
    if x.size == 0:
        return None
    r = int(np.ceil(p * x.size * (1.0 - 4.0 * np.finfo(float).eps)))
    return float(x[min(max(r, 1), x.size) - 1])


@dataclass
class Quantile:
    """An order-statistic quantile of censored values.  When it falls among the censored samples
    (+-inf) it is not identifiable: `censored` is True, `value` is +-inf and `bound` the worst
    value that is known (the worst ok value), so the quantile reads "> bound" ("< bound")."""

    p: float
    value: Optional[float]
    censored: bool = False
    bound: Optional[float] = None

    def text(self, digits: int = 4, scale: float = 1.0) -> str:
        """'> v' / '< v' when censored ('failed' with no known value), else the number."""
        if self.value is None:
            return "-"
        if self.censored:
            if self.bound is None:
                return "failed"
            return "%s %s" % (">" if self.value > 0 else "<", fmt(self.bound * scale, digits))
        return fmt(self.value * scale, digits)

    def as_dict(self) -> dict:
        return dict(p=self.p, value=self.value, censored=self.censored, bound=self.bound, text=self.text())


def censored_quantile(ranked: np.ndarray, p: float) -> Quantile:
    """The p-quantile (`order_statistic`) of `ranked` (`censored_values`); censored when it is
    +-inf, bounded by the largest (smallest) finite value."""
    q = order_statistic(ranked, p)
    if q is None or math.isfinite(q):
        return Quantile(p, q)
    finite = np.asarray(ranked, dtype=float)
    finite = finite[np.isfinite(finite)]
    bound = None if finite.size == 0 else float(finite.max() if q > 0 else finite.min())
    return Quantile(p, q, censored=True, bound=bound)


def worst_of(ranked: np.ndarray, st: Statuses, low_is_bad: bool = False) -> dict:
    """The worst sample as the report names it: with closed-loop failures, the first of them
    (`worst` = +-inf, `worst_status` its status); else the worst ok value (first of ties).
    Beside it the worst ok value and its sample (`worst_completed`, `worst_completed_sample`)
    and the number of censored samples.  Values None when no sample has one."""
    ranked = np.asarray(ranked, dtype=float)
    okv = np.where(st.ok & np.isfinite(ranked), ranked, np.nan)
    k_ok = None
    if np.any(~np.isnan(okv)):
        k_ok = int(np.nanargmin(okv) if low_is_bad else np.nanargmax(okv))
    censored = int(np.count_nonzero(st.closed_loop))
    k = st.first_failure() if censored else k_ok
    return dict(
        worst=None if k is None else float(ranked[k]), worst_sample=k,
        worst_status=None if k is None else st.name(int(st.status[k])),
        worst_completed=None if k_ok is None else float(ranked[k_ok]), worst_completed_sample=k_ok,
        censored=censored)


# --------------------------------------------------------------------------
# Requirements of the study (src/requirements/README.md, "Stored and reported")
# --------------------------------------------------------------------------

@dataclass
class Requirements:
    """The stored `/requirements` of a complete campaign: one entry per requirement column of
    `/requirements/pass` (N x R int64), from its attributes `columns` (names such as
    max_abs_e_x_h, mu_required, min_normal_force, peak_tau_rear_knee, contact_kept),
    `conditions`, `units` and `limits` (SI; NaN for contact_kept), the samples meeting each
    (`/requirements/met`, when stored) and the group's attributes (done, all_met, verdict, ...)."""

    names: tuple
    conditions: tuple
    units: tuple
    limits: np.ndarray
    rows: int
    met: Optional[np.ndarray] = None
    attrs: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.names)

    def limit(self, name: str) -> float:
        """The SI limit of requirement `name` (KeyError when the study does not state it)."""
        if name not in self.names:
            raise KeyError("no requirement %r (stored: %s)" % (name, ", ".join(self.names)))
        return float(self.limits[self.names.index(name)])

    def entries(self) -> list:
        """One dict per requirement: name, condition, unit, limit (SI) and met (or None)."""
        return [dict(name=n, condition=c, unit=u, limit=float(v),
                     met=None if self.met is None else int(self.met[i]))
                for i, (n, c, u, v) in enumerate(zip(self.names, self.conditions, self.units, self.limits))]


def _as_list(value: Any) -> list:
    """An attribute read by read_attr as a list (a 1-element array comes back as a scalar)."""
    if value is None:
        return []
    return list(value) if isinstance(value, (list, tuple)) else [value]


def read_requirements(f: "h5py.File", path: str = "/requirements") -> Optional[Requirements]:
    """The study's requirements as `bipedmc campaign` stores them once the file is complete
    (src/campaign/campaign_file.cpp, write_requirements_group), or None when the file has no
    `path` (a study without [requirements], or a campaign not yet complete).  Raises
    AnalysisError when the group is there but malformed (no `pass`, a missing attribute, or
    attributes whose lengths differ from the columns of `pass`)."""
    if path not in f:
        return None
    where = "%s: %s" % (f.filename, path)
    if not isinstance(f[path], h5py.Group):
        raise AnalysisError("%s is not a group" % where)
    if not has_dataset(f, path + "/pass"):
        raise AnalysisError("%s has no dataset pass (the per-sample pass/fail table)" % where)
    ds = f[path + "/pass"]
    if ds.ndim != 2:
        raise AnalysisError("%s/pass has shape %s, expected N x R" % (where, ds.shape))
    r = int(ds.shape[1])
    lists = {}
    for name in ("columns", "conditions", "units", "limits"):
        if name not in ds.attrs:
            raise AnalysisError("%s/pass has no attribute `%s`" % (where, name))
        lists[name] = _as_list(read_attr(ds, name))
        if len(lists[name]) != r:
            raise AnalysisError("%s/pass attribute `%s` has %d entries for %d columns"
                                % (where, name, len(lists[name]), r))
    try:
        limits = np.asarray([np.nan if v is None else float(v) for v in lists["limits"]], dtype=float)
    except (TypeError, ValueError) as exc:
        raise AnalysisError("%s/pass attribute `limits` is not numeric: %s" % (where, exc)) from exc
    met = None
    if has_dataset(f, path + "/met"):
        m = np.asarray(f[path + "/met"][()]).reshape(-1)
        if m.size == r:
            met = m.astype(np.int64)
    attrs = {k: read_attr(f[path], k) for k in f[path].attrs if k != "description"}
    return Requirements(names=tuple(str(x) for x in lists["columns"]),
                        conditions=tuple(str(x) for x in lists["conditions"]),
                        units=tuple(str(x) for x in lists["units"]), limits=limits,
                        rows=int(ds.shape[0]), met=met, attrs=attrs)
