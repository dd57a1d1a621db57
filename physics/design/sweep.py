"""Sweep a kite design: the pure parts of ``takoage sweep`` — the sweep file (its schema and
checks), the runs it asks for (a grid, or a seeded Latin-hypercube sample), a run's design (the
base design's TOML with the run's overrides) and conditions, and one run's result row.

The schema, with an example, is in docs/design.md (``## Sweep``); example files are in
``examples/sweeps/``. The orchestration (Dask, files, plots, progress, resume) is
``app/design/sweep_cli.py``.

Pure: no clocks, threads, files written or prints. A run is a function of the sweep and its index
alone (:func:`run_one`), so its row is the same whichever worker flies it, and in whatever order.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from physics import shapes
from physics.design import evaluate as ev

#: Environment parameters: a sweep's name → the :class:`~physics.design.evaluate.Conditions`
#: field it sets. Any other parameter is a path into the design's TOML.
ENVIRONMENT = {
    "wind": "wind_speed",
    "gust_intensity": "gust_intensity",
    "line_length": "line_length",
    "terrain": "terrain",
    "aero_model": "aero_model",
    "wind_model": "wind_model",
}
#: [evaluate] keys besides the environment's defaults: the flights' settings.
SETTINGS = {
    "seconds": "seconds",
    "seeds": "seeds",
    "envelope": "envelope",
    "grid": "grid",
    "fast": "fast",
}
#: The design TOML's top-level tables a path may start with (physics/shapes.py's schema).
DESIGN_TABLES = ("sail", "spar", "bridle", "tail", "aero")
METHODS = ("grid", "lhs")
#: A sweep of more runs than this is a typo (a 100-step grid cubed), not a study.
MAX_RUNS = 100_000
MAX_PARAMETERS = 16
#: Conditions.first_seed's top (a run flies seeds first_seed .. first_seed + seeds - 1).
_SEED_TOP = 2**32 - 101
#: Figures besides the seeded flights' that a row holds (the envelope's).
ENVELOPE_KEYS = ("min_wind_m_s", "max_wind_m_s")
#: A row's status when the run raised (its ``error`` says what).
ERROR = "error"
#: A row's status prefix when the design or the conditions were refused (the message follows).
REFUSED = "refused: "


class SweepFileError(ValueError):
    """A sweep file has a bad or missing value; the message names the field and the rule."""


@dataclass(frozen=True)
class Parameter:
    """One swept parameter.

    path: an environment name (:data:`ENVIRONMENT`) or a dotted path into the design TOML
        (``bridle.point[1]``, ``tail[*].length``: ``[*]`` sets every element).
    values: the values, for a grid (each run takes one) or, in an LHS sample, a categorical
        choice (the sample's strata pick among them evenly). None for a range.
    low, high: the range, for an LHS sample or a grid of ``steps`` evenly spaced values.
    integer: the base design holds an integer there: sampled values are rounded.
    """

    path: str
    values: tuple[Any, ...] | None = None
    low: float = math.nan
    high: float = math.nan
    steps: int = 0
    integer: bool = False

    @property
    def environment(self) -> bool:
        return self.path in ENVIRONMENT

    def grid(self) -> tuple[Any, ...]:
        """The values a grid takes."""
        if self.values is not None:
            return self.values
        vals = np.linspace(self.low, self.high, self.steps)
        return tuple(round(float(v)) if self.integer else float(v) for v in vals)

    def at(self, u: float) -> Any:
        """The value at the sample coordinate ``u`` in [0, 1)."""
        if self.values is not None:
            return self.values[min(int(u * len(self.values)), len(self.values) - 1)]
        v = self.low + u * (self.high - self.low)
        return round(v) if self.integer else float(v)

    def as_dict(self) -> dict[str, Any]:
        if self.values is not None:
            return {"path": self.path, "values": list(self.values)}
        out: dict[str, Any] = {"path": self.path, "range": [self.low, self.high]}
        return out | ({"steps": self.steps} if self.steps else {})


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file (docs/design.md, ``## Sweep``).

    name: the sweep's name. base: the base design as given (a preset name or a path).
    design: the base design's TOML document (a dict; each run copies it). method: ``grid`` or
    ``lhs``. samples: the LHS sample's size (0 for a grid). seed: the LHS sample's seed and the
    gusts' (see ``common_gusts``). parameters: the swept parameters, in column order.
    conditions: the :class:`~physics.design.evaluate.Conditions` fields every run starts from
    (the flights' settings and the environment's defaults). common_gusts: every run flies the
    gusts of seeds ``seed``, ``seed`` + 1, ... (common random numbers: rows differ by their
    parameters, not their luck); False: run i's first seed is drawn from (seed, i).
    metrics: the figures to plot.
    """

    name: str
    base: str
    design: dict[str, Any]
    method: str
    samples: int
    seed: int
    parameters: tuple[Parameter, ...]
    conditions: dict[str, Any]
    common_gusts: bool
    metrics: tuple[str, ...]
    description: str = ""

    def as_dict(self) -> dict[str, Any]:
        """The resolved sweep as plain data (sweep.json; two sweeps are the same sweep when
        these are equal)."""
        return {
            "name": self.name,
            "description": self.description,
            "base": self.base,
            "design": self.design,
            "method": self.method,
            "samples": self.samples,
            "seed": self.seed,
            "parameters": [p.as_dict() for p in self.parameters],
            "conditions": self.conditions,
            "common_gusts": self.common_gusts,
            "metrics": list(self.metrics),
        }


@dataclass(frozen=True)
class Run:
    """One run of a sweep: its ``index`` (0, 1, ...), the parameters' ``values`` (path → value,
    in the sweep's order) and the first ``seed`` of its gusts."""

    index: int
    values: dict[str, Any]
    seed: int


# ----------------------------------------------------------------------------- paths

_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[(?:\d+|\*)\])*)")
_INDEX = re.compile(r"\[(\d+|\*)\]")

Step = str | int  # a key, an index, or "*" (every element)


def parse_path(path: str) -> list[Step]:
    """``"tail[0].length"`` → ``["tail", 0, "length"]``; ``[*]`` gives ``"*"``. ValueError for
    anything else (the rule in its message)."""
    steps: list[Step] = []
    for part in path.split("."):
        m = _STEP.fullmatch(part)
        if m is None:
            raise ValueError(
                f"{path!r} is not a dotted path: keys joined by '.', each optionally followed "
                "by [index] or [*] (e.g. bridle.point[1], tail[*].length)"
            )
        steps.append(m.group(1))
        for i in _INDEX.findall(m.group(2)):
            steps.append("*" if i == "*" else int(i))
    return steps


def _set(node: Any, steps: list[Step], value: Any, done: str) -> None:
    head, rest = steps[0], steps[1:]
    if head == "*" or isinstance(head, int):
        if not isinstance(node, list):
            raise ValueError(f"{done} is not an array (it cannot take [{head}])")
        if head == "*":
            if not node:
                raise ValueError(f"{done} is empty: [*] sets none")
            items = range(len(node))
        else:
            if not 0 <= head < len(node):
                raise ValueError(
                    f"{done}[{head}] is out of range: {done} has {len(node)} entries "
                    f"(0..{len(node) - 1})"
                )
            items = [head]
        for i in items:
            if rest:
                _set(node[i], rest, value, f"{done}[{i}]")
            else:
                node[i] = copy.deepcopy(value)
        return
    if not isinstance(node, dict):
        raise ValueError(f"{done} is not a table (it has no key {head!r})")
    where = f"{done}.{head}" if done else head
    if not rest:
        node[head] = copy.deepcopy(value)
        return
    if head not in node:
        if isinstance(rest[0], int) or rest[0] == "*":
            raise ValueError(f"{where} is not in the design (an array must exist to index it)")
        node[head] = {}  # an optional table ([aero]) the base design leaves out
    _set(node[head], rest, value, where)


def apply(design: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """A copy of the design TOML document with each ``path → value`` of ``overrides`` set
    (environment names are skipped). ValueError naming the path if one does not fit the
    document (an index out of range, a key under a number)."""
    doc = copy.deepcopy(design)
    for path, value in overrides.items():
        if path not in ENVIRONMENT:
            _set(doc, parse_path(path), value, "")
    return doc


def _get(node: Any, steps: list[Step]) -> Any:
    """The value at ``steps`` (the first element for ``[*]``), or None if it is absent."""
    for s in steps:
        if s == "*":
            s = 0
        if isinstance(s, int):
            if not isinstance(node, list) or not 0 <= s < len(node):
                return None
            node = node[s]
        elif isinstance(node, dict) and s in node:
            node = node[s]
        else:
            return None
    return node


# ----------------------------------------------------------------------------- the sweep file


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _type(v: Any) -> str:
    return shapes._toml_type(v)  # the TOML names the kite files' messages use


def _only(d: dict[str, Any], allowed: tuple[str, ...], where: str) -> None:
    unknown = sorted(set(d) - set(allowed))
    if unknown:
        raise SweepFileError(
            f"unknown key {where + '.' if where else ''}{unknown[0]} "
            f"(allowed: {', '.join(sorted(allowed))})"
        )


def _table(doc: dict[str, Any], key: str) -> dict[str, Any]:
    v = doc.get(key, {})
    if not isinstance(v, dict):
        raise SweepFileError(f"[{key}] must be a table, got {_type(v)}")
    return v


def _int(d: dict[str, Any], key: str, where: str, lo: int, hi: int, default: int) -> int:
    v = d.get(key, default)
    if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
        raise SweepFileError(
            f"{where}.{key} must be an integer within {lo}..{hi}, got {_type(v)} {v!r}"
        )
    return v


def _base(base: Any, root: Path) -> tuple[str, dict[str, Any]]:
    """The base design's name as given and its TOML document (validated by physics.shapes)."""
    if not isinstance(base, str) or not base:
        raise SweepFileError(
            f"base must be a preset name ({', '.join(shapes.preset_names())}) or a kite .toml "
            f"path, got {_type(base)} {base!r}"
        )
    path = (root / base) if base.endswith(".toml") else shapes.PRESETS / f"{base}.toml"
    try:
        shapes.load(path if base.endswith(".toml") else base)  # its checks name the field
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except shapes.KiteFileError as e:
        raise SweepFileError(f"base: {e}") from e
    doc.setdefault("name", path.stem)
    return base, doc


def _parameter(p: Any, i: int, method: str, design: dict[str, Any], root: Path) -> Parameter:
    where = f"parameter[{i}]"
    if not isinstance(p, dict):
        raise SweepFileError(f"{where} must be a table ([[parameter]]), got {_type(p)}")
    _only(p, ("path", "values", "range", "steps"), where)
    path = p.get("path")
    if not isinstance(path, str) or not path:
        raise SweepFileError(f"{where}.path must be a string, got {_type(path)} {path!r}")
    integer = False
    if path not in ENVIRONMENT:
        try:
            steps = parse_path(path)
        except ValueError as e:
            raise SweepFileError(f"{where}.path: {e}") from e
        if steps[0] not in DESIGN_TABLES or len(steps) < 2:
            raise SweepFileError(
                f"{where}.path {path!r} is neither an environment name "
                f"({', '.join(ENVIRONMENT)}) nor a path into a design table "
                f"({', '.join(DESIGN_TABLES)}), e.g. bridle.point[1]"
            )
        base = _get(design, steps)
        integer = isinstance(base, int) and not isinstance(base, bool)
        try:
            probe = apply(design, {path: base if base is not None else 0.0})
        except ValueError as e:
            raise SweepFileError(f"{where}.path: {e}") from e
        if base is None:  # a key the base design leaves out: the schema must know it
            try:
                shapes.from_dict(probe)
            except shapes.KiteFileError as e:
                if "unknown key" in str(e):
                    raise SweepFileError(f"{where}.path {path!r}: {e}") from e
    values, rng, n = p.get("values"), p.get("range"), p.get("steps", 0)
    if (values is None) == (rng is None):
        raise SweepFileError(f"{where} ({path}) needs exactly one of values = [...] or range")
    if values is not None:
        if not isinstance(values, list) or not values:
            raise SweepFileError(f"{where}.values must be a non-empty array, got {_type(values)}")
        if "steps" in p:
            raise SweepFileError(f"{where}.steps goes with range, not values")
        if path == "terrain":
            values = [_terrain(v, f"{where}.values", root) for v in values]
        for j, v in enumerate(values):
            _environment(path, v, f"{where}.values[{j}]")
        return Parameter(path, values=tuple(values), integer=integer)
    if not (isinstance(rng, list) and len(rng) == 2 and all(_is_number(v) for v in rng)):
        raise SweepFileError(
            f"{where}.range must be [low, high], two finite numbers, got {_type(rng)} {rng!r}"
        )
    low, high = float(rng[0]), float(rng[1])
    if not low < high:
        raise SweepFileError(f"{where}.range must have low < high, got {rng!r}")
    for j, v in enumerate((low, high)):
        _environment(path, v, f"{where}.range[{j}]")
    if method == "grid":
        n = _int(p, "steps", where, 2, MAX_RUNS, 0) if "steps" in p else 0
        if n == 0:
            raise SweepFileError(f"{where}: a grid over a range needs steps (2 or more)")
    elif "steps" in p:
        raise SweepFileError(f"{where}.steps is for a grid; an LHS sample has [sample].samples")
    return Parameter(path, low=low, high=high, steps=n, integer=integer)


def _environment(path: str, v: Any, where: str) -> None:
    """An environment parameter's value checked as [evaluate]'s are (by Conditions alone), so a
    wind of "fast" or 20 m/s is the sweep file's error, not a column of refused rows; a design
    path's values are the runs' to refuse (a design that does not load is a result)."""
    if path not in ENVIRONMENT:
        return
    try:
        ev.Conditions(**{ENVIRONMENT[path]: v})
    except (ValueError, TypeError) as e:
        raise SweepFileError(f"{where}: {e}") from e


def _terrain(v: Any, where: str, root: Path) -> str:
    from physics import terrain

    if isinstance(v, str) and v in terrain.SHAPES:
        return v
    if isinstance(v, str) and v.lower().endswith(".png"):
        p = root / v
        if not p.is_file():
            raise SweepFileError(f"{where}: terrain file {str(p)!r} does not exist")
        return str(p)
    raise SweepFileError(
        f"{where}: a terrain is one of {', '.join(sorted(terrain.SHAPES))} or a .png file, "
        f"got {_type(v)} {v!r}"
    )


def _conditions(table: dict[str, Any], root: Path) -> tuple[dict[str, Any], bool]:
    """[evaluate] → Conditions keywords (each checked by Conditions alone, so a refusal names
    its key) and common_gusts."""
    keys = (*SETTINGS, *ENVIRONMENT, "common_gusts")
    _only(table, keys, "evaluate")
    common = table.get("common_gusts", True)
    if not isinstance(common, bool):
        raise SweepFileError(f"evaluate.common_gusts must be true or false, got {common!r}")
    out: dict[str, Any] = {}
    for key, v in table.items():
        if key == "common_gusts":
            continue
        field = {**SETTINGS, **ENVIRONMENT}[key]
        if key == "terrain":
            v = _terrain(v, "evaluate.terrain", root)
        one: dict[str, Any] = {field: v}
        try:
            ev.Conditions(**one)
        except (ValueError, TypeError) as e:
            raise SweepFileError(f"evaluate.{key}: {e}") from e
        out[field] = v
    return out, common


def from_dict(doc: dict[str, Any], root: Path = Path(".")) -> Sweep:
    """Validate a sweep document (docs/design.md, ``## Sweep``); relative paths (the base
    design, terrain PNGs) are relative to ``root``. SweepFileError names the field and the rule."""
    _only(doc, ("name", "description", "base", "sample", "parameter", "evaluate", "plot"), "")
    name = doc.get("name", "sweep")
    description = doc.get("description", "")
    if not isinstance(name, str) or not isinstance(description, str):
        raise SweepFileError("name and description must be strings")
    if "base" not in doc:
        raise SweepFileError("base is missing: a preset name or a kite .toml path")
    base, design = _base(doc["base"], root)

    sample = _table(doc, "sample")
    _only(sample, ("method", "samples", "seed"), "sample")
    method = sample.get("method", "grid")
    if method not in METHODS:
        raise SweepFileError(f"sample.method must be one of {', '.join(METHODS)}, got {method!r}")
    seed = _int(sample, "seed", "sample", 0, _SEED_TOP, 0)
    if method == "lhs":
        if "samples" not in sample:
            raise SweepFileError("sample.samples is missing: an LHS sample needs its size")
        samples = _int(sample, "samples", "sample", 1, MAX_RUNS, 0)
    elif "samples" in sample:
        raise SweepFileError("sample.samples is for method = 'lhs'; a grid takes every value")
    else:
        samples = 0

    params_in = doc.get("parameter")
    if not isinstance(params_in, list) or not params_in:
        raise SweepFileError("parameter is missing: at least one [[parameter]] table")
    if len(params_in) > MAX_PARAMETERS:
        raise SweepFileError(f"parameter: at most {MAX_PARAMETERS}, got {len(params_in)}")
    params = tuple(_parameter(p, i, method, design, root) for i, p in enumerate(params_in))
    paths = [p.path for p in params]
    for i, path in enumerate(paths):
        if path in paths[:i]:
            raise SweepFileError(f"parameter[{i}].path {path!r} is swept twice")
    if method == "grid":
        n = math.prod(len(p.grid()) for p in params)
        if n > MAX_RUNS:
            raise SweepFileError(f"the grid has {n} runs; at most {MAX_RUNS}")

    cond, common = _conditions(_table(doc, "evaluate"), root)
    plot = _table(doc, "plot")
    _only(plot, ("metrics",), "plot")
    known = (*ev.METRIC_KEYS, *ENVELOPE_KEYS)
    metrics = plot.get("metrics", list(known))
    if not isinstance(metrics, list) or not metrics:
        raise SweepFileError("plot.metrics must be a non-empty array of figure names")
    for m in metrics:
        if m not in known:
            raise SweepFileError(f"plot.metrics: unknown figure {m!r} (known: {', '.join(known)})")
    return Sweep(
        name=name,
        base=base,
        design=design,
        method=method,
        samples=samples,
        seed=seed,
        parameters=params,
        conditions=cond,
        common_gusts=common,
        metrics=tuple(metrics),
        description=description,
    )


def load(path: str | Path) -> Sweep:
    """Read and validate a sweep file; SweepFileError names the file, the field and the rule."""
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as e:
        raise SweepFileError(f"cannot read sweep file {p}: {e.strerror or e}") from e
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise SweepFileError(f"sweep file {p} is not valid TOML: {e}") from e
    try:
        return from_dict(doc, p.parent)
    except SweepFileError as e:
        raise SweepFileError(f"sweep file {p}: {e}") from e


# ----------------------------------------------------------------------------- the runs


def latin_hypercube(n: int, d: int, seed: int) -> np.ndarray:
    """(n, d) points in [0, 1)^d, one in each of the n strata of every axis, seeded. The same
    method as scipy.stats.qmc.LatinHypercube, written out so that the sample does not change
    with scipy's seeding (its ``seed`` became ``rng`` in 1.15): numpy's PCG64 is stable."""
    rng = np.random.default_rng(seed)
    u = np.empty((n, d))
    for j in range(d):
        u[:, j] = (rng.permutation(n) + rng.random(n)) / n
    return u


def run_seed(sweep: Sweep, index: int) -> int:
    """The first gust seed of run ``index``: the sweep's seed (common gusts), or drawn from
    (seed, index) — never from which worker flies it or when."""
    if sweep.common_gusts:
        return sweep.seed
    state = np.random.SeedSequence([sweep.seed, index]).generate_state(1)
    return int(state[0]) % (_SEED_TOP + 1)


def runs(sweep: Sweep) -> list[Run]:
    """Every run of the sweep, by index: a grid in row-major order (the last parameter varies
    fastest), or the LHS sample's points in the order drawn."""
    params = sweep.parameters
    if sweep.method == "grid":
        axes = [p.grid() for p in params]
        n = math.prod(len(a) for a in axes)
        points = []
        for i in range(n):
            vals, rest = [], i
            for a in reversed(axes):
                rest, k = divmod(rest, len(a))
                vals.append(a[k])
            points.append(vals[::-1])
    else:
        u = latin_hypercube(sweep.samples, len(params), sweep.seed)
        points = [[p.at(float(x)) for p, x in zip(params, row, strict=True)] for row in u]
    return [
        Run(i, {p.path: v for p, v in zip(params, vals, strict=True)}, run_seed(sweep, i))
        for i, vals in enumerate(points)
    ]


# ----------------------------------------------------------------------------- a run's row


def columns(sweep: Sweep) -> list[str]:
    """The row schema, in order: ``run`` (its index), each parameter (by its path), ``seed``
    (the first gust seed), each figure's mean (its key) and standard deviation over the seeds
    (``<key>_std``), the envelope's edges and limits, ``simulated_s``, ``status``, ``error``."""
    figures = [c for k in ev.METRIC_KEYS for c in (k, f"{k}_std")]
    tail = ["low_limit", "top_limit", "simulated_s", "status", "error"]
    return ["run", *(p.path for p in sweep.parameters), "seed", *figures, *ENVELOPE_KEYS, *tail]


def _row(sweep: Sweep, run: Run, status: str, error: str = "") -> dict[str, Any]:
    row: dict[str, Any] = {c: math.nan for c in columns(sweep)}
    row.update({"run": run.index, **run.values, "seed": run.seed})
    row.update({"low_limit": "", "top_limit": "", "simulated_s": 0.0})
    row.update({"status": status, "error": error})
    return row


def failed(sweep: Sweep, run: Run, exc: BaseException) -> dict[str, Any]:
    """The row of a run that raised ``exc``: status ``error``, the error ``Type: message``."""
    return _row(sweep, run, ERROR, f"{type(exc).__name__}: {exc}")


def conditions(sweep: Sweep, run: Run) -> ev.Conditions:
    """The run's conditions: the sweep's with its environment parameters and seed (ValueError
    naming the field for a refused value)."""
    env = {ENVIRONMENT[k]: v for k, v in run.values.items() if k in ENVIRONMENT}
    return ev.Conditions(**{**sweep.conditions, **env, "first_seed": run.seed})


def run_one(sweep: Sweep, run: Run) -> dict[str, Any]:
    """Fly ``run`` (one of :func:`runs`) and return its row (:func:`columns`). A design or a
    condition the checks refuse is a row (status ``refused: <why>``), a design that cannot fly
    one too (evaluate's status), and so is a run that raises (status ``error``): never an
    exception."""
    try:
        kite = shapes.from_dict(apply(sweep.design, run.values), str(sweep.design["name"]))
        cond = conditions(sweep, run)
    except (ValueError, TypeError) as e:  # KiteFileError is a ValueError
        return _row(sweep, run, REFUSED + str(e), str(e))
    try:
        result = ev.evaluate(kite, cond)
    except Exception as e:  # the sweep goes on: the row says what went wrong
        return failed(sweep, run, e)
    row = _row(sweep, run, result.status)
    for k, s in result.metrics.items():
        row[k], row[f"{k}_std"] = s.mean, s.std
    row.update(
        {
            "min_wind_m_s": result.min_wind_m_s,
            "max_wind_m_s": result.max_wind_m_s,
            "low_limit": result.low_limit,
            "top_limit": result.top_limit,
            "simulated_s": result.simulated_s,
        }
    )
    return row


def warm_up(sweep: Sweep) -> None:
    """Fly one short flight of the base design in each wind model the sweep's runs use, so that
    numba's kernels are compiled (and cached) once here rather than by every worker at once."""
    seen: set[str] = set()
    for run in runs(sweep):
        try:
            cond = conditions(sweep, run)
        except ValueError:
            continue
        if cond.model in seen:
            continue
        seen.add(cond.model)
        quick = dataclasses.replace(cond, seconds=6.0, seeds=1, envelope=False)
        try:
            ev.evaluate(shapes.from_dict(copy.deepcopy(sweep.design)), quick)
        except Exception:
            continue  # the run itself will record what is wrong
