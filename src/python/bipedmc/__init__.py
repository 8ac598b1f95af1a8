"""bipedmc: Monte Carlo robustness of a five-link biped's sliding mode controller, from Python.

The C++ engine (``bipedmc._core``) runs everything; this package gives it Python types::

    import bipedmc
    study = bipedmc.Study("studies/paper.toml")        # or Study.from_toml(text), Study({...})
    study.controller.Lambda = [40, 40, 40]            # validated like a study file
    sim = bipedmc.simulate(study)                     # NumPy arrays: sim.t, sim.e, sim.tau, ...
    c = bipedmc.campaign(study, samples=64, threads=2)  # GIL released, Ctrl-C stops it
    worst = c.worst("max_abs_e")                      # sample index
    replay = c.replay(worst)                          # its full time series
    rep = bipedmc.report(c)

Units are SI (m, kg, s, N, N m, rad); every setting's unit is in its property's docstring.
Errors in a study raise ValueError with the command line's one-line message
("<file>: key '<section.key>': <problem>").  See src/python/README.md.
"""

from __future__ import annotations

import json as _json
import math as _math
import numbers as _numbers
import os as _os
import tempfile as _tempfile
import tomllib as _tomllib
from dataclasses import dataclass as _dataclass
from dataclasses import field as _field
from typing import Any, Dict, List, Optional, Tuple

import numpy as _np

from . import _core
from ._core import RefusedError

__version__ = _core.version
#: Instruction set of the engine's build: "generic" or "x86-64-v3" (CMake option BIPEDMC_ISA; the
#: root attribute isa of every file it writes).
isa: str = _core.isa
#: The git commit and the library versions of the engine's build, as `bipedmc --version` and the
#: root attributes commit and libraries of every file it writes give them.
commit: str = _core.commit
libraries: str = _core.libraries
__all__ = [
    "Study",
    "Simulation",
    "Campaign",
    "Report",
    "Comparison",
    "Design",
    "Tune",
    "Margins",
    "Synthesis",
    "RefusedError",
    "simulate",
    "campaign",
    "load",
    "report",
    "compare",
    "design",
    "tune",
    "margin",
    "synthesize",
    "SAMPLED_NAMES",
    "STATUS_NAMES",
]

#: Names of the 26 sampled coordinates of a campaign (columns of Campaign.perturbation).
SAMPLED_NAMES: List[str] = list(_core.sampled_names())
#: Names of the sample statuses by code (0 = "ok").
STATUS_NAMES: List[str] = list(_core.status_names())
#: Class of each status code: "ok", "design" (the design of (20)-(21) gave no controller) or
#: "closed_loop" (the controller ran and failed: a censored observation, src/campaign/README.md).
STATUS_CLASSES: List[str] = list(_core.status_classes())

_SECTIONS, _SETTINGS = _core.settings()
_METRICS = _core.metric_info()  # (name, cols, units, column names, description)
_SERIES = _core.series_info()  # (name, units, column set)

# ---------------------------------------------------------------------------------------
# TOML text of a dict: the values as the engine's writer formats them, so that the reader
# sees exactly the numbers given (shortest round-trip floats).


def _toml_key(key: str) -> str:
    bare = key and all(c.isalnum() or c in "_-" for c in key) and key.isascii()
    return key if bare else _core.format_toml_string(key)


def _toml_value(value: Any, where: str) -> str:
    if isinstance(value, _np.ndarray):
        value = value.tolist()
    if isinstance(value, (bool, _np.bool_)):
        return "true" if value else "false"
    if isinstance(value, _numbers.Integral):
        return str(int(value))
    if isinstance(value, _numbers.Real):
        x = float(value)
        if _math.isnan(x):
            return "nan"
        if _math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return _core.format_toml_float(x)
    if isinstance(value, str):
        return _core.format_toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v, where) for v in value) + "]"
    if isinstance(value, dict):
        items = ", ".join(f"{_toml_key(str(k))} = {_toml_value(v, where + '.' + str(k))}" for k, v in value.items())
        return "{ " + items + " }" if items else "{}"
    raise ValueError(f"key '{where}': {type(value).__name__} is not a study value (number, string, bool, list, dict)")


def _toml_text(d: Dict[str, Any], name: str) -> str:
    """A study file of the dict {section: {key: value}} (top-level keys first, as TOML wants)."""
    if not isinstance(d, dict):
        raise ValueError(f"{name}: a study is a dict of sections, got {type(d).__name__}")
    lines = []
    try:
        for key, value in d.items():
            if not isinstance(value, dict):
                lines.append(f"{_toml_key(str(key))} = {_toml_value(value, str(key))}")
        for key, value in d.items():
            if isinstance(value, dict):
                lines.append(f"\n[{_toml_key(str(key))}]")
                for k, v in value.items():
                    lines.append(f"{_toml_key(str(k))} = {_toml_value(v, str(key) + '.' + str(k))}")
    except ValueError as e:
        raise ValueError(f"{name}: {e}") from None
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
# Study


def _as_python(value: Any, type_: str) -> Any:
    if type_.startswith("vec") and isinstance(value, list):
        return _np.array(value, dtype=float)
    return value


class _Section:
    """A [section] of a study (or a sub-table such as reference.x_h): its keys are properties."""

    __slots__ = ("_study", "_path")

    def __init__(self, study: "Study", path: tuple):
        self._study = study
        self._path = path

    def _get(self, key: str, type_: str) -> Any:
        table = self._study.to_dict()
        for p in self._path:
            table = table.get(p, {})
        if key not in table:
            raise AttributeError(f"{'.'.join(self._path + (key,))} is not set")
        return _as_python(table[key], type_)

    def _set(self, key: str, value: Any) -> None:
        self._study[".".join(self._path + (key,))] = value

    def to_dict(self) -> Dict[str, Any]:
        table = self._study.to_dict()
        for p in self._path:
            table = table.get(p, {})
        return table

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _Section.__slots__ or isinstance(getattr(type(self), name, None), property):
            object.__setattr__(self, name, value)
        else:
            raise AttributeError(f"[{'.'.join(self._path)}] has no key '{name}' (see bipedmc.Study.schema())")

    def __repr__(self) -> str:
        return f"<[{'.'.join(self._path)}] {self.to_dict()!r}>"

    def __dir__(self):
        return [k for k in dir(type(self)) if not k.startswith("_")]


def _setting_doc(type_: str, unit: str, doc: str, range_: str) -> str:
    parts = [doc[:1].upper() + doc[1:] + "."]
    parts.append(f"Type: {type_}.")
    if unit:
        parts.append(f"Unit: {unit}.")
    if range_:
        parts.append(f"Range: {range_}.")
    return "  ".join(parts)


def _property(key: str, type_: str, doc: str) -> property:
    return property(lambda self: self._get(key, type_), lambda self, v: self._set(key, v), doc=doc)


def _subsection(cls: type, path: tuple, doc: str) -> property:
    return property(lambda self: cls(self._study, path), doc=doc)


def _class_name(path: tuple) -> str:
    return "".join(p[:1].upper() + p[1:] for p in ("_".join(path)).split("_")) + "Section"


def _build_section_classes() -> Dict[str, type]:
    """One class per [section] (and per sub-table), properties and docstrings from describe()."""
    tree: Dict[tuple, list] = {}
    for section, key, type_, unit, doc, range_ in _SETTINGS:
        parts = tuple([section] + key.split("."))
        tree.setdefault(parts[:-1], []).append((parts[-1], type_, unit, doc, range_))
    docs = dict(_SECTIONS)
    classes: Dict[tuple, type] = {}
    for path in sorted(tree, key=len, reverse=True):  # sub-tables first
        ns: Dict[str, Any] = {"__slots__": (), "__doc__": docs.get(path[0], "") if len(path) == 1 else ""}
        for key, type_, unit, doc, range_ in tree[path]:
            ns[key] = _property(key, type_, _setting_doc(type_, unit, doc, range_))
        for sub, cls in classes.items():
            if len(sub) == len(path) + 1 and sub[: len(path)] == path:
                ns[sub[-1]] = _subsection(cls, sub, f"[{'.'.join(sub)}] sub-table.")
                ns["__doc__"] = ns["__doc__"] or "sub-table"
        classes[path] = type(_class_name(path), (_Section,), ns)
    return {path[0]: cls for path, cls in classes.items() if len(path) == 1}


_SECTION_CLASSES = _build_section_classes()


class Study:
    """A study: every setting of a study file (README, "Study files"), validated by the engine.

    ``Study()`` is the defaults, ``Study(path)`` reads a study file, ``Study(dict)`` takes the
    same sections and keys as a file.  Sections are attributes (``study.controller.Lambda``,
    ``study.reference.x_h.start``), keys also by dotted name (``study["controller.Lambda"]``).
    Assigning a value re-validates the whole study with the reader of study files: a bad value
    raises ValueError with the command line's message and leaves the study unchanged.
    Assigning a dict to a section (``study.design = {"samples": 8}``) replaces the section as a
    study file's table would: keys it does not give take their defaults.
    """

    __slots__ = ("_config", "_name")

    def __init__(self, source: Any = None, *, name: Optional[str] = None):
        if source is None:
            self._name = name or "<defaults>"
            self._config = _core.StudyConfig.parse("", self._name)
        elif isinstance(source, dict):
            self._name = name or "<dict>"
            self._config = _core.StudyConfig.parse(_toml_text(source, self._name), self._name)
        elif isinstance(source, (str, _os.PathLike)):
            self._name = _os.fspath(source)
            self._config = _core.StudyConfig.load(self._name)
        else:
            raise TypeError(f"Study(): a path, a dict or None, got {type(source).__name__}")

    @classmethod
    def from_file(cls, path: "str | _os.PathLike[str]") -> "Study":
        """Reads a study file (TOML), as ``bipedmc campaign PATH`` does."""
        return cls(path)

    @classmethod
    def from_toml(cls, text: str, name: str = "<string>") -> "Study":
        """Parses the text of a study file; ``name`` stands for the file in messages."""
        s = cls.__new__(cls)
        s._name = name
        s._config = _core.StudyConfig.parse(text, name)
        return s

    @classmethod
    def from_dict(cls, d: Dict[str, Any], name: str = "<dict>") -> "Study":
        """A study from {section: {key: value}}, the keys of a study file."""
        return cls(d, name=name)

    @classmethod
    def _wrap(cls, config: Any, name: str) -> "Study":
        s = cls.__new__(cls)
        s._name = name
        s._config = config
        return s

    @staticmethod
    def schema() -> str:
        """The Markdown schema of every section and key (``bipedmc schema``)."""
        return _core.schema_markdown()

    @property
    def source_path(self) -> str:
        """The study file it was read from ('' for a string or a dict)."""
        return self._config.source_path

    @property
    def source_text(self) -> str:
        """The study text stored in every output: the file's text, or the TOML of the settings
        after a change (or for a dict)."""
        return self._config.source_text

    def to_toml(self, header: str = "") -> str:
        """Every key as a complete study file (``parse(to_toml())`` gives the same study)."""
        return self._config.toml(header)

    def to_dict(self) -> Dict[str, Any]:
        """Every section and key as nested dicts (vectors as lists)."""
        return _tomllib.loads(self._config.toml())

    def copy(self) -> "Study":
        return Study._wrap(self._config.copy(), self._name)

    def differences(self, other: "Study") -> List[str]:
        """Keys whose values differ (doubles compared bit for bit)."""
        return list(self._config.differences(other._config))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Study) and not self.differences(other)

    __hash__ = None  # type: ignore[assignment]

    def __getitem__(self, key: str) -> Any:
        table: Any = self.to_dict()
        for p in key.split("."):
            if not isinstance(table, dict) or p not in table:
                raise KeyError(key)
            table = table[p]
        type_ = next((t for s, k, t, *_ in _SETTINGS if f"{s}.{k}" == key), "")
        return _as_python(table, type_)

    def __setitem__(self, key: str, value: Any) -> None:
        d = self.to_dict()
        parts = key.split(".")
        table = d
        for p in parts[:-1]:
            table = table.setdefault(p, {})
            if not isinstance(table, dict):
                raise ValueError(f"{self._name}: key '{key}': '{p}' is not a table")
        table[parts[-1]] = value
        config = _core.StudyConfig.parse(_toml_text(d, self._name), self._name)
        config.source_path = self._config.source_path
        self._config = config

    def __getattr__(self, name: str) -> Any:
        cls = _SECTION_CLASSES.get(name)
        if cls is None:
            raise AttributeError(f"a study has no section '{name}' (see bipedmc.Study.schema())")
        return cls(self, (name,))

    def __setattr__(self, name: str, value: Any) -> None:
        if name in Study.__slots__:
            object.__setattr__(self, name, value)
        elif name in _SECTION_CLASSES and isinstance(value, dict):
            d = self.to_dict()
            d[name] = value
            config = _core.StudyConfig.parse(_toml_text(d, self._name), self._name)
            config.source_path = self._config.source_path
            self._config = config
        else:
            raise AttributeError(f"a study has no section '{name}' (or assign a dict to a section)")

    def __dir__(self):
        return sorted(set(object.__dir__(self)) | set(_SECTION_CLASSES))

    def __repr__(self) -> str:
        return f"<bipedmc.Study {self.study.name!r} from {self._name}>"


# ---------------------------------------------------------------------------------------
# Simulation


class Simulation:
    """One closed-loop DSP simulation: every /trajectory/ series as a NumPy array (rows = output
    times; read-only views of the C++ result, no copy), the headline metrics and the status."""

    def __init__(self, holder: Any, name: str = "<simulation>"):
        self._h = holder
        self._series = holder.series()
        for a in self._series.values():
            a.flags.writeable = False
        self.study: Study = Study._wrap(holder.study, name)
        #: "ok", "unreachable", "singular", "integration_failed", "contact_lost", "design_infeasible"
        self.status: str = holder.status
        self.status_code: int = holder.status_code
        self.message: str = holder.message
        self.steps: int = holder.steps
        self.rhs_evaluations: int = holder.rhs_evaluations
        self.wall_time: float = holder.wall_time
        #: alpha the controller used ((21) when alpha_from_epsilon) [s/m, s/m, s/rad]
        self.alpha: _np.ndarray = holder.alpha
        #: nu_i of (20) behind alpha [-]
        self.nu: _np.ndarray = holder.nu
        #: the campaign metrics of this run (src/campaign/README.md), by name; None for a file
        #: that lacks a series they need
        self.metrics: Optional[Dict[str, Any]] = holder.metrics

    @property
    def ok(self) -> bool:
        return self.status_code == 0

    @property
    def series(self) -> Dict[str, _np.ndarray]:
        """Every trajectory series by name (the datasets of /trajectory/ in a simulate file)."""
        return dict(self._series)

    def write(self, path: "str | _os.PathLike[str]") -> None:
        """Writes the simulate file ``bipedmc simulate`` writes (same layout and content)."""
        self._h.write(_os.fspath(path))

    def __repr__(self) -> str:
        return f"<bipedmc.Simulation {self.status}, {len(self.t)} output times>"


def _series_property(name: str, units: str, columns: str) -> property:
    shape = "N" if not columns else f"N x {columns}"
    return property(lambda self: self._series[name], doc=f"/trajectory/{name} [{units}], {shape}.")


for _name, _units, _columns in _SERIES:
    setattr(Simulation, _name, _series_property(_name, _units, _columns))


def simulate(
    study: Study,
    perturbation: "Optional[Any]" = None,
    sample: Optional[int] = None,
    *,
    samples: int = 0,
    seed: Optional[int] = None,
) -> Simulation:
    """Simulates the study's [perturbation] and [initial] error (``bipedmc simulate``).

    perturbation: these 26 sampled values instead (a row of Campaign.perturbation; no
    implementation factors, the sensing noise of stream (seed, 0): Campaign.replay(i) is the
    campaign's row); sample: replay sample i of the study's campaign (``simulate --sample i``:
    its values, implementation factors and noise stream (seed, i); give ``samples`` and ``seed``
    when the campaign was run with other values than the study's).  seed: the sensing noise's
    (``--seed``; the study's by default).
    """
    p = None if perturbation is None else [float(x) for x in _np.asarray(perturbation, dtype=float).ravel()]
    return Simulation(_core.simulate(study._config, p, sample, samples, seed), study._name)


# ---------------------------------------------------------------------------------------
# Campaign


def _metric_columns(name: str, cols: int, columns: List[str]) -> List[str]:
    if cols == 1:
        return [name]
    return [f"{name}.{c}" for c in columns] if len(columns) == cols else [f"{name}.{k}" for k in range(cols)]


class _Choices(dict):
    """A dict whose missing key is a KeyError naming the keys it has."""

    def __init__(self, what: str) -> None:
        super().__init__()
        self._what = what

    def __missing__(self, key: Any) -> Any:
        have = ", ".join(sorted(self)) or "none (no /worst_case: bipedmc search adds it)"
        raise KeyError(f"no {self._what} {key!r}: stored: {have}")


class Campaign:
    """A Monte Carlo campaign: per sample its status, its 26 sampled values and its metrics, as
    NumPy arrays (rows = samples).  From bipedmc.campaign() (in memory, or the file it wrote) or
    bipedmc.load(path)."""

    def __init__(self, holder: Any):
        self._h = holder
        arrays = holder.arrays()
        #: per sample: status code (-1 pending, 0 ok; STATUS_NAMES)
        self.status: _np.ndarray = arrays["status"]
        #: N x 26 sampled values, columns SAMPLED_NAMES (relative errors, then initial errors)
        self.perturbation: _np.ndarray = arrays["perturbation"]
        #: N x F implementation factors of [implementation_uncertainty], columns factor_names
        #: (N x 0 when the campaign varies none)
        self.factors: _np.ndarray = arrays["factors"]
        self.factor_names: List[str] = list(holder.factor_names)
        #: per-sample metrics by name: N, or N x columns (metric_units / metric_columns)
        self.metrics: Dict[str, _np.ndarray] = arrays["metrics"]
        #: failure reason per sample ('' when ok)
        self.messages: List[str] = list(arrays["messages"])
        self.path: str = holder.path  #: the campaign file ('' in memory)
        self.samples: int = holder.samples  #: N
        self.seed: int = holder.seed
        self.design: str = holder.design  #: sampling design
        self.study_hash: str = holder.study_hash
        self.done: int = holder.done  #: samples with a status
        self.computed: int = holder.computed  #: samples computed by this run
        self.wall_time: float = holder.wall_time  #: [s] of this run
        self.has_worst_case: bool = holder.has_worst_case  #: the file holds a worst-case search
        self.study: Study = Study._wrap(holder.study, self.path or "<campaign>")

    metric_units = {m[0]: m[2] for m in _METRICS}
    metric_columns = {m[0]: _metric_columns(m[0], m[1], list(m[3])) for m in _METRICS}
    metric_descriptions = {m[0]: m[4] for m in _METRICS}

    @property
    def status_names(self) -> List[str]:
        """Status of each sample by name ("pending" for -1)."""
        return ["pending" if s < 0 else STATUS_NAMES[s] for s in self.status]

    @property
    def frame(self) -> Any:
        """The table as a pandas DataFrame (index = sample; status, the 26 sampled values, every
        metric column such as "max_abs_e.x_h"); None when pandas is not installed."""
        try:
            import pandas as pd
        except ImportError:
            return None
        cols: Dict[str, Any] = {"status": self.status, "status_name": self.status_names}
        for k, n in enumerate(SAMPLED_NAMES):
            cols[n] = self.perturbation[:, k]
        for name, a in self.metrics.items():
            names = self.metric_columns[name]
            if a.ndim == 1:
                cols[names[0]] = a
            else:
                for k, n in enumerate(names):
                    cols[n] = a[:, k]
        return pd.DataFrame(cols, index=pd.RangeIndex(self.samples, name="sample"))

    @property
    def failure_classes(self) -> List[str]:
        """Class of each sample: "ok", "design", "closed_loop" (STATUS_CLASSES), "pending"."""
        return ["pending" if s < 0 else STATUS_CLASSES[s] for s in self.status]

    @property
    def censored(self) -> _np.ndarray:
        """True for the samples that failed in closed loop: their metrics are known only up to the
        failure, and the statistics rank them beyond every value (the report's rule)."""
        classes = _np.array(STATUS_CLASSES + ["pending"])
        return classes[_np.where(self.status < 0, len(STATUS_CLASSES), self.status)] == "closed_loop"

    def values(self, metric: str, column: Optional[int] = None, low_is_bad: bool = False) -> _np.ndarray:
        """A metric as the report ranks it: the stored value of the samples that ended ok, +inf
        (-inf with low_is_bad) for the samples that failed in closed loop (censored: beyond every
        value), NaN for design failures and pending samples; a multi-column metric is reduced by
        its worst column unless ``column`` is given."""
        if metric not in self.metrics:
            raise KeyError(f"no metric {metric!r}: one of {', '.join(sorted(self.metrics))}")
        a = self.metrics[metric]
        if a.ndim == 2 and column is not None and not 0 <= column < a.shape[1]:
            raise ValueError(f"column {column} of {metric}: one of 0..{a.shape[1] - 1} ({self.metric_columns[metric]})")
        if a.ndim == 2:
            if column is not None:
                a = a[:, column]
            else:  # the worst column of each row; NaN where the row has no value
                fill = _np.inf if low_is_bad else -_np.inf
                filled = _np.where(_np.isnan(a), fill, a)
                reduced = filled.min(axis=1) if low_is_bad else filled.max(axis=1)
                a = _np.where(_np.isnan(a).all(axis=1), _np.nan, reduced)
        ok = self.status == 0
        out = _np.where(ok, a, _np.nan)
        return _np.where(self.censored, -_np.inf if low_is_bad else _np.inf, out)

    def exceedance(self, metric: str, limit: float, column: Optional[int] = None, low_is_bad: bool = False) -> "tuple[int, int]":
        """(k, n): of the n samples with a controller and a value, k beyond ``limit`` (above it;
        below with low_is_bad), every closed-loop failure counted as beyond (the report's rule)."""
        v = self.values(metric, column, low_is_bad)
        has = ~_np.isnan(v)
        beyond = (v < limit) if low_is_bad else (v > limit)
        return int(_np.count_nonzero(beyond & has)), int(_np.count_nonzero(has))

    def worst(self, metric: str = "max_abs_e", column: Optional[int] = None, low_is_bad: bool = False) -> int:
        """Index of the sample with the largest value of a metric (smallest with low_is_bad) as
        the report ranks it (``values``): the first sample that failed in closed loop when any
        did, else the worst of those that ended ok; a multi-column metric is reduced by its
        worst column unless ``column`` is given.  ValueError when none has a value."""
        a = self.values(metric, column, low_is_bad)
        if _np.isnan(a).all():
            raise ValueError(f"no sample has a value of {metric}")
        return int(_np.nanargmin(a) if low_is_bad else _np.nanargmax(a))

    def _report_json(self) -> Dict[str, Any]:
        """The report of this campaign (``bipedmc report``), computed once."""
        if getattr(self, "_report", None) is None:
            self._report = report(self).json
        return self._report

    @property
    def verdict(self) -> Optional[str]:
        """The verdict of the study's [requirements] yield ("pass", "fail", "inconclusive"), as the
        report states it; None when the study gives no yield target."""
        r = self._report_json().get("requirements", {})
        return r.get("verdict", {}).get("verdict")

    @property
    def requirements(self) -> Dict[str, Any]:
        """The report's requirements section: each requirement's met / n / rate (failures
        attributed to the requirement they break), done, design_failures, all_met and the
        verdict; {} when the study states none."""
        return self._report_json().get("requirements", {})

    def requirement_results(self) -> Tuple[List[str], _np.ndarray]:
        """Per-sample results of the study's [requirements]: (names, N x R array of 1 met, 0 not
        met, -1 pending), the table ``bipedmc campaign`` stores as ``/requirements/pass``, by the
        same evaluator (a failure breaks the requirement it belongs to); ([], N x 0) without
        requirements.  Works in memory too."""
        r = self._h.requirement_results()
        return list(r["names"]), r["pass"]

    @property
    def worst_case(self) -> Dict[str, Dict[str, Any]]:
        """The stored worst-case search per objective (``/worst_case``, as the report reads it):
        sampled_max, searched_max, sampled_failures and the best run (its best_values, the
        nonzero sampled values by name, best_status, start_sample / start_corner); {} without a
        stored search."""
        out = _Choices("stored worst point")
        for name, o in self._report_json().get("worst_case_search", {}).items():
            runs = o.get("runs", [])
            best = max(runs, key=lambda r: float(r["best_value"])) if runs else None
            out[name] = {k: o[k] for k in ("sampled_max", "searched_max", "sampled_failures") if k in o}
            out[name]["best"] = best
        return out

    def replay(self, i: Optional[int] = None, *, worst: Optional[str] = None) -> Simulation:
        """The full time series of sample i, or of the stored worst point of search objective
        ``worst`` (e.g. "mu_required"): ``bipedmc simulate --from FILE --sample i | --worst NAME``,
        the same engine call (src/app/replay.hpp).  A sample is its row bit for bit: its 26
        values, its implementation factors and its sensing-noise stream (seed, i).  Its write()
        stores the CLI's replay attributes for a campaign read from a file."""
        if (i is None) == (worst is None):
            raise ValueError("replay: give exactly one of a sample index i and worst=NAME")
        if i is not None and not 0 <= int(i) < self.samples:
            raise ValueError(f"replay: sample {i} is outside the campaign's {self.samples} samples")
        return Simulation(self._h.replay(None if i is None else int(i), worst or ""), self.path or "<campaign>")

    def save(self, path: "str | _os.PathLike[str]", overwrite: bool = False) -> None:
        """Writes the campaign file ``bipedmc campaign`` writes for these samples (no worst-case
        search: ``bipedmc search FILE`` adds it)."""
        self._h.save(_os.fspath(path), overwrite)

    def __repr__(self) -> str:
        return f"<bipedmc.Campaign {self.done} of {self.samples} samples{', ' + self.path if self.path else ''}>"


def campaign(
    study: Study,
    samples: int = 0,
    threads: int = 0,
    seed: Optional[int] = None,
    out: "Optional[str | _os.PathLike[str]]" = None,
    progress: bool = True,
    *,
    force: bool = False,
    resume: bool = False,
    search: bool = True,
) -> Campaign:
    """Runs a campaign on the engine's parallel loop (``bipedmc campaign``), the GIL released.

    samples, threads, seed: as --samples, --threads, --seed (0 / None: the study's).  Without
    ``out`` the campaign stays in memory; with it the file is the CLI's, bit for bit (every
    dataset but /metrics/wall_time), with the worst-case search phase unless search=False;
    force / resume as --force / --resume.  Ctrl-C (SIGINT) raises KeyboardInterrupt once the
    samples in flight are done; with ``out`` every finished sample is kept (resume=True completes
    it).  progress: the CLI's progress lines on stderr.
    """
    return Campaign(
        _core.campaign(study._config, samples, threads, seed, "" if out is None else _os.fspath(out), progress,
                       force, resume, search)
    )


def load(path: "str | _os.PathLike[str]") -> "Campaign | Simulation":
    """A campaign file as a Campaign, a simulate file as a Simulation."""
    p = _os.fspath(path)
    if _core.is_campaign_file(p):
        return Campaign(_core.load_campaign(p))
    return Simulation(_core.load_simulation(p), p)


# ---------------------------------------------------------------------------------------
# Report, compare, design, tune


@_dataclass
class Report:
    """The robustness report of a campaign (``bipedmc report``): the JSON of
    ``<stem>.report.json`` as ``json`` and its Markdown; the headline numbers as attributes."""

    json: Dict[str, Any]
    markdown: str
    samples: int = 0
    done: int = 0
    status: Dict[str, int] = _field(default_factory=dict)
    failure_rate: Dict[str, Any] = _field(default_factory=dict)
    metrics: Dict[str, Any] = _field(default_factory=dict)

    @classmethod
    def _of(cls, text: str, markdown: str) -> "Report":
        j = _json.loads(text)
        return cls(
            json=j,
            markdown=markdown,
            samples=j.get("samples", 0),
            done=j.get("done", 0),
            status=j.get("status", {}),
            failure_rate=j.get("failure_rate", {}),
            metrics=j.get("metrics", {}),
        )


def _campaign_holder(c: "Campaign | str | _os.PathLike[str]") -> Any:
    return c._h if isinstance(c, Campaign) else _core.load_campaign(_os.fspath(c))


def report(c: "Campaign | str | _os.PathLike[str]", level: float = 0.95, delta: float = 0.01, search: bool = True) -> Report:
    """The report of a campaign (in memory or a file); runs no simulation."""
    return Report._of(*_campaign_holder(c).report(level, delta, search))


@_dataclass
class Comparison:
    """``bipedmc compare BASELINE CANDIDATE``: the JSON, its Markdown and the verdict."""

    json: Dict[str, Any]
    markdown: str
    verdict: str = ""
    statement: str = ""


def compare(
    baseline: "Campaign | str | _os.PathLike[str]",
    candidate: "Campaign | str | _os.PathLike[str]",
    alpha: float = 0.01,
    bootstrap: int = 2000,
    seed: int = 1,
) -> Comparison:
    """Statistical regression test between two campaigns of the same uncertainty box."""
    with _tempfile.TemporaryDirectory(prefix="bipedmc_compare_") as tmp:
        paths = []
        for k, c in enumerate((baseline, candidate)):
            if isinstance(c, Campaign) and not c.path:
                p = _os.path.join(tmp, f"{('baseline', 'candidate')[k]}.h5")
                c.save(p)
                paths.append(p)
            else:
                paths.append(c.path if isinstance(c, Campaign) else _os.fspath(c))
        text, md = _core.compare(paths[0], paths[1], alpha, bootstrap, seed)
    j = _json.loads(text)
    return Comparison(json=j, markdown=md, verdict=j.get("verdict", ""), statement=j.get("statement", ""))


@_dataclass
class Design:
    """``bipedmc design``: eta, K_min, sigma, alpha from (20)-(21) over the uncertainty box."""

    eta: _np.ndarray  #: [N m], 5
    k_min: float  #: [-]
    sigma: _np.ndarray  #: [m/s^2, m/s^2, rad/s^2]
    nu: _np.ndarray  #: nu_i of (20) with these gains, max over the box [-]
    alpha: _np.ndarray  #: [s/m, s/m, s/rad]
    C_eta: _np.ndarray  #: worst (|C_hat| eta)_i [m/s^2, m/s^2, rad/s^2]
    coupling: _np.ndarray  #: what (20) neglects [-]
    worst: List[Dict[str, Any]]  #: per design target: sampled and searched worst case
    study: Study  #: the study with the designed [controller]
    samples: int
    evaluations: int
    threads: int
    wall_time: float


def design(study: Study, threads: int = 0) -> Design:
    """The Lyapunov design of the study's [design] section (``bipedmc design``)."""
    d = _core.design(study._config, threads)
    keys = Design.__dataclass_fields__
    args = {k: d[k] for k in keys if k in d and k != "study"}
    return Design(study=Study._wrap(d["study"], "<design>"), **args)


@_dataclass
class Tune:
    """``bipedmc tune``: G gain sets x M common samples, objectives, Pareto set, recommendation."""

    factor_names: List[str]
    scale: _np.ndarray  #: G x 5 scale factors (factor_names)
    objective_names: List[str]
    objective_units: List[str]
    objectives: _np.ndarray  #: G x 9, every one minimised (objective_names)
    pareto: _np.ndarray  #: G booleans: non-dominated
    base: _np.ndarray  #: G booleans: the study's own gains
    samples: int  #: M
    objective: str  #: the objective minimised
    constraints: str
    recommended: int  #: gain set, -1 when none meets the constraints
    closest: int
    feasible: int
    reason: str
    failed: int
    computed: int
    threads: int
    wall_time: float
    study: Optional[Study]  #: the study with the recommended gains (None without one)

    @property
    def frame(self) -> Any:
        """Gain sets as a pandas DataFrame (factors, objectives, pareto); None without pandas."""
        try:
            import pandas as pd
        except ImportError:
            return None
        cols: Dict[str, Any] = {n: self.scale[:, k] for k, n in enumerate(self.factor_names)}
        cols.update({n: self.objectives[:, k] for k, n in enumerate(self.objective_names)})
        cols["pareto"] = self.pareto
        cols["base"] = self.base
        return pd.DataFrame(cols, index=pd.RangeIndex(len(self.pareto), name="gain_set"))


def tune(study: Study, threads: int = 0, gain_sets: int = 0, samples: int = 0, progress: bool = True) -> Tune:
    """The tune sweep of the study's [tune] section, in memory (``bipedmc tune`` without its file);
    gain_sets, samples as --gain-sets, --samples.  Ctrl-C raises KeyboardInterrupt."""
    d = _core.tune(study._config, threads, gain_sets, samples, progress)
    s = d.pop("study")
    return Tune(study=None if s is None else Study._wrap(s, "<tune>"), **d)


@_dataclass
class Margins:
    """``bipedmc margin``: how far the box (and each parameter alone, the initial state, the control
    rate and delay) can grow before a requirement breaks (src/margin/README.md).  ``json`` is the
    CLI's ``--json`` file parsed, ``markdown`` its ``--markdown`` file."""

    json: Dict[str, Any]
    markdown: str
    fails_own_study: bool  #: the study's own box or implementation fails at its worst case (exit 1)

    @property
    def k_star(self) -> Optional[float]:
        """The deterministic margin of the parameter box, k*_det (None when that axis did not run)."""
        p = self.json.get("parameters") or {}
        d = p.get("deterministic") or {}
        return d.get("k_star")


@_dataclass
class Synthesis:
    """``bipedmc synthesize``: robust gain synthesis by outer approximation (src/synthesis/README.md).
    ``study`` is the study with the final gains; ``certified`` says whether the search finds no
    violation of [requirements] over the box at them; ``infeasibility`` names what binds when not."""

    certified: bool
    variables: List[str]  #: the varied gain coordinates ("Lambda_x_h", "eta_1", ...)
    values: List[float]  #: their final values
    y: List[float]  #: their log factors ln(g / g_0)
    requirements: List[str]
    iterations: List[Dict[str, Any]]  #: per outer iteration: scenarios, objective, adversary_worst, added, found_by
    scenarios: int
    simulations: int
    infeasibility: Optional[str]
    verification: Dict[str, Any]  #: the study's own campaign (fresh samples) and the margins
    #: [synthesis] box_scale other than 1 or objective "box_scale": the front, one synthesis per box
    #: scale k ("points": k, certified, objective, y, iterations, simulations, pareto; "chosen": the
    #: index whose gains these are; "k_certified", "k_failed": the bracket of the largest certified k)
    front: Optional[Dict[str, Any]]
    #: [synthesis] distribution or integral_start lists: one synthesis per structural choice ("runs":
    #: distribution, integral_start, certified, objective, y, iterations, simulations, violated,
    #: violation; "chosen": the index whose gains and structure these are)
    structures: Optional[Dict[str, Any]]
    summary: str  #: the command's summary lines
    study: Study

    @property
    def gains(self) -> Dict[str, float]:
        """The final value of every varied coordinate, by name."""
        return dict(zip(self.variables, self.values))


def synthesize(
    study: Study,
    out: str = "",
    write_study: str = "",
    resume: bool = False,
    force: bool = False,
    threads: int = 0,
    progress: bool = True,
) -> Synthesis:
    """Robust gain synthesis of the study's [synthesis] against its [requirements] (``bipedmc
    synthesize``, the same engine call: src/app/synthesis_pipeline.hpp); out, write_study, resume,
    force, threads as --out, --write-study, --resume, --force, --threads ("" out: no file).
    Ctrl-C raises KeyboardInterrupt (the file keeps every complete iteration)."""
    d = _core.synthesize(study._config, out, write_study, resume, force, threads, progress)
    s = d.pop("study")
    return Synthesis(study=Study._wrap(s, "<synthesize>"), **d)


def margin(
    study: Study,
    samples: int = 0,
    evaluations: int = -1,
    seed: Optional[int] = None,
    threads: int = 0,
    only: str = "",
    progress: bool = True,
) -> Margins:
    """The robustness margins of the study against its [requirements] (``bipedmc margin``, the same
    engine call: src/app/margins.hpp); samples, evaluations, seed, threads, only as --samples,
    --evaluations, --seed, --threads, --only.  Ctrl-C raises KeyboardInterrupt."""
    text, md, fails = _core.margin(study._config, samples, evaluations, seed, threads, only, progress)
    return Margins(json=_json.loads(text), markdown=md, fails_own_study=bool(fails))
