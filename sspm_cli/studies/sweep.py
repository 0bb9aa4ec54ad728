"""Design-space sweeps: many config keys at once, every design a full config, Pareto fronts.

A sweep takes a base config and a set of numeric config keys (``geometry.n``, ``damping.weights.1``,
``payload.inertia.0``, ``struts``, ``limits.stroke``, ...), each over a range: a grid (a count per key,
the Cartesian product, the first key slowest) or a scrambled Sobol design (``scipy.stats.qmc``, seeded).
Design ``i`` is the base config with those keys set to the ``i``-th point, validated like any config
(a combination the schema refuses is a row with ``feasible = False`` and the reason, not an error), and
evaluated by the same model code as ``sspm evaluate``: theta and delta (eq. 17, eq. 4) and, with specs,
every step (e) quantity of :data:`sspm_cli.model.specs.QUANTITIES` with its margin.  The columns follow
that tuple: a quantity added to step (e) (such as the coupling over the workspace) becomes a column, an
objective and part of ``feasible`` without a change here.

The sweep is cut into chunks by design index (chunk ``c`` holds designs ``[c s, (c + 1) s)``): a chunk's
rows depend only on the sweep's settings and ``c``, never on what runs it or which chunks ran before, so
an in-process run, a local cluster and a remote one give the same numbers.  :func:`evaluate_chunk` is a
plain function of plain data (the JSON-able :meth:`SweepPlan.manifest` and the chunk number) so that any
worker with sspm installed can run it.  The designs of a chunk are resolved into Design batches with
:func:`~sspm_cli.config.resolve.design_from_config` (arrays over the designs), grouped only by the keys
that cannot vary inside a batch (the strut count, limits, specs, ...).

No Dask here (see :mod:`sspm_cli.studies.sweep_dask`), no command-line vocabulary: errors name the key.
"""

from __future__ import annotations

import math
import time
import types
import typing
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import BaseModel

from .._version import __version__
from ..config.load import apply_overrides, validate_config
from ..errors import ConfigError
from ..config.resolve import design_from_config
from ..config.schema import Config
from ..model.evaluate import evaluate
from ..model.specs import AT_LEAST, AT_MOST, QUANTITIES, QUANTITY
from .map_space import MASK_DESCRIPTIONS, MASK_REASONS
from .maps import mask_codes


class SweepError(ConfigError):
    """A bad sweep request, phrased as the one line the user sees (it names the key)."""


#: Designs of one chunk: theta alone costs microseconds a design, step (e) about 50 ms and 4 MB a
#: design (workspace samples x strut pairs), so the default chunk keeps a worker near 250 MB either way.
CHUNK_SIZE = 4096
CHUNK_SIZE_SPECS = 64
MAX_CHUNK_SIZE = 65536
MAX_CHUNK_SIZE_SPECS = 1024
#: A sweep with more designs than this needs an explicit confirmation (hours of CPU with specs).
CONFIRM_DESIGNS = 1_000_000
#: Sobol points are 30-bit (scipy's default): at most 2**30 of them.
MAX_SAMPLES = 2**30
MAX_GRID_DESIGNS = 2**40
MANIFEST_FORMAT = 1

#: Keys that vary inside one Design batch (everything else groups the designs of a chunk).
BATCHED_KEYS = {f"geometry.{name}" for name in ("r_a", "n", "r_b", "alpha", "beta", "h", "H", "L")} | {
    "payload.mass", "payload.inertia.0", "payload.inertia.1", "payload.inertia.2",
    *(f"damping.weights.{k}" for k in range(5))}


# ---------------------------------------------------------------------------------------------
# keys

def _members(annotation) -> tuple:
    """The members of a union annotation (``float | None`` -> float, None), else the annotation alone."""
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return typing.get_args(annotation)
    return (annotation,)


def key_kind(key: str) -> type:
    """``float`` or ``int``: the type of the numeric config key ``key`` (a ``.``-path, list entries by
    0-based index).  Raises :class:`SweepError` for a key that is not in the schema or not a number."""
    parts = key.split(".")
    # where the path has got to: a section (a pydantic model), a list (of its element annotation) or a number
    model: type[BaseModel] | list | None = Config
    annotation: Any = None
    for depth, part in enumerate(parts):
        if model is None:
            raise SweepError(f"{key}: {'.'.join(parts[:depth])} is a number, not a section")
        if isinstance(model, list):  # a list of the element annotation
            if not part.isdigit():
                raise SweepError(f"{key}: {'.'.join(parts[:depth])} is a list; give an index, e.g. "
                                 f"{'.'.join(parts[:depth])}.0")
            annotation, model = model[0], None
            continue
        field = model.model_fields.get(part)
        if field is None:
            raise SweepError(f"{key}: unknown key (allowed here: {', '.join(model.model_fields)})")
        annotation, model = field.annotation, None
        for member in _members(annotation):
            if isinstance(member, type) and issubclass(member, BaseModel):
                model = member
            elif typing.get_origin(member) is list and depth + 1 < len(parts):
                model = list(typing.get_args(member))
    if model is not None and not isinstance(model, list):
        raise SweepError(f"{key}: a section, not a number; give one of its keys, e.g. "
                         f"{key}.{next(iter(model.model_fields))}")
    kinds = {t for t in _members(annotation) if t in (float, int)}
    if not kinds:
        raise SweepError(f"{key}: not a numeric key; a sweep varies numbers (for example geometry.n)")
    return float if float in kinds else int


@dataclass(frozen=True)
class SweepKey:
    """One swept key over ``[low, high]``: ``count`` grid points, or ``None`` in a Sobol design."""

    key: str
    low: float
    high: float
    count: int | None = None

    def as_dict(self) -> dict:
        return {"key": self.key, "low": self.low, "high": self.high, "count": self.count}


def _check_key(item: SweepKey, sobol: bool) -> SweepKey:
    kind = key_kind(item.key)
    low, high = float(item.low), float(item.high)
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise SweepError(f"{item.key}: give a range lo:hi of finite numbers with lo < hi, got {low:g}:{high:g}")
    if sobol:
        if item.count is not None:
            raise SweepError(f"{item.key}: a Sobol design draws its points; give lo:hi without a count")
        if kind is int:
            raise SweepError(f"{item.key}: a whole-number key; sweep it on a grid lo:hi:N, not in a Sobol design")
        return SweepKey(item.key, low, high, None)
    count = item.count
    if count is None or int(count) != count or count < 2:
        raise SweepError(f"{item.key}: a grid needs a count N >= 2 (lo:hi:N), got {count}")
    if kind is int:
        axis = np.linspace(low, high, int(count))
        if not np.all(axis == np.round(axis)):
            raise SweepError(f"{item.key}: a whole-number key, but lo:hi:N = {low:g}:{high:g}:{count} "
                             f"gives fractions; choose N so that the step is whole (e.g. 6:12:4)")
    return SweepKey(item.key, low, high, int(count))


# ---------------------------------------------------------------------------------------------
# the plan

@dataclass(frozen=True)
class SweepPlan:
    """What to sweep: the base config (validated, as data), the keys, the points, the chunking."""

    config: dict                  # the base config's data (Config.model_dump(mode="json"))
    keys: tuple[SweepKey, ...]
    samples: int | None           # None: a grid
    seed: int
    chunk_size: int
    specs: bool

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(k.key for k in self.keys)

    @property
    def designs(self) -> int:
        if self.samples is not None:
            return self.samples
        return math.prod(self.grid_shape())

    def grid_shape(self) -> tuple[int, ...]:
        """The grid's point count along each key (a grid only: every key has a count)."""
        shape = tuple(k.count for k in self.keys if k.count is not None)
        if len(shape) != len(self.keys):
            raise ValueError("a Sobol design has no grid")
        return shape

    @property
    def chunks(self) -> int:
        return -(-self.designs // self.chunk_size)

    def chunk_range(self, chunk: int) -> tuple[int, int]:
        """Design indices ``[start, stop)`` of chunk ``chunk``."""
        start = chunk * self.chunk_size
        return start, min(start + self.chunk_size, self.designs)

    def axes(self) -> list[np.ndarray]:
        """The grid's values along each key (a grid only)."""
        return [np.linspace(k.low, k.high, count) for k, count in zip(self.keys, self.grid_shape())]

    def values(self, start: int, stop: int) -> np.ndarray:
        """(stop - start, keys) swept values of designs ``[start, stop)``."""
        if self.samples is None:
            index = np.unravel_index(np.arange(start, stop), self.grid_shape())
            return np.stack([axis[i] for axis, i in zip(self.axes(), index)], axis=-1)
        from scipy.stats import qmc

        sobol = qmc.Sobol(len(self.keys), scramble=True, rng=np.random.default_rng(self.seed))
        if start:
            sobol.fast_forward(start)
        with warnings.catch_warnings():  # balance needs a power of 2 in total, not in every chunk
            warnings.simplefilter("ignore", UserWarning)
            unit = sobol.random(stop - start)
        low = np.array([k.low for k in self.keys])
        high = np.array([k.high for k in self.keys])
        return low + unit * (high - low)

    def manifest(self) -> dict:
        """The settings as plain JSON-able data: what :func:`evaluate_chunk` needs and what a resumed run
        must match."""
        return {"format": MANIFEST_FORMAT, "sspm": __version__, "config": self.config,
                "keys": [k.as_dict() for k in self.keys], "samples": self.samples, "seed": self.seed,
                "chunk_size": self.chunk_size, "specs": self.specs, "designs": self.designs, "chunks": self.chunks}

    @classmethod
    def from_manifest(cls, manifest: dict) -> "SweepPlan":
        return cls(config=manifest["config"], keys=tuple(SweepKey(**k) for k in manifest["keys"]),
                   samples=manifest["samples"], seed=manifest["seed"], chunk_size=manifest["chunk_size"],
                   specs=manifest["specs"])


def plan_sweep(config: Config, keys, samples: int | None = None, seed: int = 0, chunk_size: int | None = None,
               specs: bool = False) -> SweepPlan:
    """Check a sweep request and return its plan.  ``keys``: :class:`SweepKey` s, each with a ``count``
    (a grid) or all without (a Sobol design of ``samples`` points drawn with ``seed``)."""
    keys = tuple(keys)
    if not keys:
        raise SweepError("no key to sweep: give at least one numeric config key with its range")
    names = [k.key for k in keys]
    for name in names:
        if names.count(name) > 1:
            raise SweepError(f"{name}: given twice; sweep each key once")
    sobol = samples is not None
    if samples is not None and not (1 <= samples <= MAX_SAMPLES and int(samples) == samples):
        raise SweepError(f"samples: give a whole number from 1 to {MAX_SAMPLES:,} (2**30), got {samples}")
    if not sobol and any(k.count is None for k in keys):
        missing = next(k.key for k in keys if k.count is None)
        raise SweepError(f"{missing}: a grid needs a count N (lo:hi:N), or draw a Sobol design with samples")
    keys = tuple(_check_key(k, sobol) for k in keys)
    for pair in (("geometry.r_a", "geometry.n"), ("geometry.H", "geometry.L")):
        if set(pair) <= set(names):
            raise SweepError(f"{pair[1]}: {pair[0]} is swept too; a config gives one of {pair[0]} and {pair[1]}")
    if not 0 <= int(seed) < 2**63 or int(seed) != seed:
        raise SweepError(f"seed: give a whole number >= 0, got {seed}")
    limit = MAX_CHUNK_SIZE_SPECS if specs else MAX_CHUNK_SIZE
    size = (CHUNK_SIZE_SPECS if specs else CHUNK_SIZE) if chunk_size is None else chunk_size
    if int(size) != size or not 1 <= size <= limit:
        raise SweepError(f"chunk size: give a whole number from 1 to {limit:,}{' with specs' if specs else ''}, "
                         f"got {size}")
    plan = SweepPlan(config=config.model_dump(mode="json"), keys=keys, samples=None if samples is None else int(samples),
                     seed=int(seed) if sobol else 0, chunk_size=int(size), specs=bool(specs))
    if not sobol and plan.designs > MAX_GRID_DESIGNS:
        raise SweepError(f"{' x '.join(str(k.count) for k in keys)} = {plan.designs:,} designs is more than "
                         f"{MAX_GRID_DESIGNS:,}; lower the counts")
    _DesignBuilder(plan)  # the keys must fit this config's structure
    return plan


# ---------------------------------------------------------------------------------------------
# one chunk

class _DesignBuilder:
    """Builds and validates the config of each design of a plan."""

    def __init__(self, plan: SweepPlan):
        self.plan = plan
        self.kinds = [key_kind(k.key) for k in plan.keys]
        # the structure every design shares: alternatives removed (n drops r_a, H makes fixed_H, ...)
        data = plan.config
        for k, kind in zip(plan.keys, self.kinds):
            value = int(k.low) if kind is int else k.low
            try:
                data = apply_overrides(data, [f"{k.key}={value!r}"])
            except ConfigError as exc:
                raise SweepError(f"{k.key}: {str(exc).split(': ', 1)[-1]}") from None
        self.data = data
        self.paths = [tuple(k.key.split(".")) for k in plan.keys]
        base = Config.model_validate(plan.config)
        touched = {path[0] for path in self.paths} | {"geometry"}
        # untouched sections go in already validated (pydantic does not validate an instance again)
        self.fixed = {name: getattr(base, name) for name in Config.model_fields if name not in touched}
        self.group_columns = [j for j, k in enumerate(plan.keys) if k.key not in BATCHED_KEYS]

    def config_data(self, point) -> dict:
        """The data of the design with the swept keys at ``point`` (one value per key)."""
        data = dict(self.data)
        copied = set()
        for path, kind, value in zip(self.paths, self.kinds, point):
            node = data
            for depth, part in enumerate(path[:-1]):
                child = node[int(part)] if isinstance(node, list) else node[part]
                if path[:depth + 1] not in copied:  # copy only the containers on the way
                    child = list(child) if isinstance(child, list) else dict(child)
                    if isinstance(node, list):
                        node[int(part)] = child
                    else:
                        node[part] = child
                    copied.add(path[:depth + 1])
                node = child
            leaf = int(value) if kind is int else float(value)
            if isinstance(node, list):
                node[int(path[-1])] = leaf
            else:
                node[path[-1]] = leaf
        return data

    def validate(self, point) -> Config | str:
        """The design's validated config, or the one-line reason it is not a valid config."""
        data = self.config_data(point)
        data.update(self.fixed)
        try:
            return validate_config(data, "config")
        except ConfigError as exc:
            return str(exc).removeprefix("config: ")


def _design_arrays(configs: list[Config]) -> dict:
    """``design_from_config`` keyword arrays of configs that share everything but these values."""
    held = configs[0].held
    values = {"r_a": [c.geometry.radius_a for c in configs], "r_b": [c.geometry.r_b for c in configs],
              "alpha": [c.geometry.alpha for c in configs], "beta": [c.geometry.beta for c in configs],
              "h": [c.geometry.h for c in configs], held: [getattr(c.geometry, held) for c in configs],
              "mass": [c.payload.mass for c in configs],
              "Ixx": [c.payload.inertia[0] for c in configs], "Iyy": [c.payload.inertia[1] for c in configs],
              "Izz": [c.payload.inertia[2] for c in configs], "weights": [c.effective_weights() for c in configs]}
    return {name: np.asarray(v, dtype=float) for name, v in values.items()}


def column_names(plan: SweepPlan) -> list[str]:
    """The columns of a sweep's rows, in order: ``design`` (its index), each key, ``valid`` (a config and
    a machine), ``feasible`` (valid and, with specs, meeting every spec given), ``reason`` (why not, ""
    when feasible), ``theta_deg``, ``delta`` and with specs each quantity and its ``margin.`` (relative, >= 0 when met)."""
    names = ["design", *plan.names, "valid", "feasible", "reason", "theta_deg", "delta"]
    if plan.specs:
        names += [q.name for q in QUANTITIES] + [f"margin.{q.name}" for q in QUANTITIES]
    return names


def evaluate_rows(plan: SweepPlan, values: np.ndarray, first: int = 0) -> dict[str, np.ndarray]:
    """The rows of the designs with the swept keys at ``values`` (N, keys), numbered from ``first``."""
    from ..config.resolve import config_specs

    size = values.shape[0]
    builder = _DesignBuilder(plan)
    rows = {"design": np.arange(first, first + size, dtype=np.int64)}
    for j, (k, kind) in enumerate(zip(plan.keys, builder.kinds)):
        rows[k.key] = values[:, j].astype(np.int64) if kind is int else values[:, j].astype(float)
    valid = np.zeros(size, dtype=bool)
    feasible = np.zeros(size, dtype=bool)
    reason = np.full(size, "", dtype=object)
    theta, delta = np.full(size, np.nan), np.full(size, np.nan)
    quantities = {q.name: np.full(size, np.nan) for q in QUANTITIES} if plan.specs else {}
    margins = {q.name: np.full(size, np.nan) for q in QUANTITIES} if plan.specs else {}

    groups: dict[tuple, list[int]] = {}
    configs: dict[int, Config] = {}
    for i in range(size):
        checked = builder.validate(values[i])
        if isinstance(checked, str):
            reason[i] = checked
            continue
        configs[i] = checked
        groups.setdefault(tuple(values[i, builder.group_columns]), []).append(i)
    for members in groups.values():  # in order of first appearance: deterministic
        index = np.array(members)
        config = configs[members[0]]
        design = design_from_config(config, **_design_arrays([configs[i] for i in members]))
        result = evaluate(design, parts=False)
        codes = mask_codes(design, result)
        ok = codes == 0
        theta[index] = np.where(ok, np.degrees(result.theta), np.nan)
        delta[index] = np.where(ok, result.delta, np.nan)
        valid[index] = ok
        passes = ok.copy()
        for member in np.flatnonzero(~ok):
            reason[index[member]] = MASK_DESCRIPTIONS[MASK_REASONS[codes[member] - 1]]
        if plan.specs:
            evaluation = config_specs(config, design)
            for q in QUANTITIES:
                quantities[q.name][index] = np.where(ok, evaluation.values[q.name], np.nan)
            for name, margin in evaluation.margins().items():
                margins[name][index] = np.where(ok, margin, np.nan)
            met = {name: evaluation.ok(name) for name in evaluation.required}
            passes &= evaluation.passed
            for member in np.flatnonzero(ok & ~evaluation.passed):
                reason[index[member]] = "fails " + ", ".join(name for name, flag in met.items() if not flag[member])
        feasible[index] = passes
    rows |= {"valid": valid, "feasible": feasible, "reason": reason, "theta_deg": theta, "delta": delta}
    rows |= quantities
    rows |= {f"margin.{name}": value for name, value in margins.items()}
    return rows


def evaluate_chunk(manifest: dict, chunk: int) -> tuple[dict[str, np.ndarray], dict]:
    """The rows of chunk ``chunk`` of the sweep ``manifest`` (:meth:`SweepPlan.manifest`) and what the
    evaluation took (``seconds`` of wall clock, ``cpu_seconds`` of this thread).  A plain function of
    plain data: what a Dask worker runs."""
    started, cpu = time.perf_counter(), time.thread_time()
    plan = SweepPlan.from_manifest(manifest)
    start, stop = plan.chunk_range(chunk)
    rows = evaluate_rows(plan, plan.values(start, stop), first=start)
    return rows, {"seconds": time.perf_counter() - started, "cpu_seconds": time.thread_time() - cpu}


def config_row(plan: SweepPlan) -> dict:
    """The row of the base config's own design, its key columns at the config's values (``geometry.n``
    of an ``r_a`` config, ``geometry.H`` of a fixed_L one: the resolved value)."""
    alone = SweepPlan(config=plan.config, keys=(), samples=None, seed=0, chunk_size=1, specs=plan.specs)
    rows = evaluate_rows(alone, np.zeros((1, 0)))
    design = design_from_config(Config.model_validate(plan.config))
    resolved = {"geometry.n": design.n[0], "geometry.r_a": design.r_a[0], "geometry.H": design.H[0],
                "geometry.L": design.L[0]}
    row = {}
    for key in plan.names:
        node: Any = plan.config
        for part in key.split("."):
            node = node[int(part)] if isinstance(node, list) else node.get(part) if isinstance(node, dict) else None
        row[key] = float(resolved.get(key, np.nan) if node is None else node)
    return row | {name: rows[name][0] for name in column_names(alone) if name != "design"}


# ---------------------------------------------------------------------------------------------
# objectives and the Pareto front

@dataclass(frozen=True)
class Objective:
    """A Pareto objective: a row column, minimised or maximised."""

    name: str
    column: str
    maximise: bool

    @property
    def sense(self) -> str:
        return "max" if self.maximise else "min"


def objective(plan: SweepPlan, name: str, sense: str | None = None) -> Objective:
    """The objective ``name`` (``theta`` or ``theta_deg``, ``delta``, a step (e) quantity, or a swept key),
    minimised or maximised as ``sense`` says ("min", "max"); without it, a quantity's requirement says (at
    least: maximised, at most: minimised) and theta and delta are minimised."""
    if sense not in (None, "min", "max"):
        raise SweepError(f"{name}: the sense of an objective is min or max, got {sense!r}")
    column = {"theta": "theta_deg"}.get(name, name)
    natural: str | None
    if column in ("theta_deg", "delta"):
        natural = "min"
    elif column in QUANTITY:
        if not plan.specs:
            raise SweepError(f"{name}: a step (e) quantity; evaluate the specs to use it as an objective")
        natural = {AT_LEAST: "max", AT_MOST: "min", None: None}[QUANTITY[column].sense]
    elif column in plan.names:
        natural = None
    else:
        choices = ["theta", "delta", *plan.names] + ([q.name for q in QUANTITIES] if plan.specs else [])
        raise SweepError(f"{name}: not a column of this sweep; choose from {', '.join(choices)}")
    chosen = sense or natural
    if chosen is None:
        raise SweepError(f"{name}: no requirement says whether more is better; give {name}:min or {name}:max")
    return Objective(name, column, chosen == "max")


def objective_matrix(rows: dict, objectives) -> np.ndarray:
    """(N, m) objective values, each to be minimised (maximised ones negated)."""
    return np.stack([-np.asarray(rows[o.column], dtype=float) if o.maximise else np.asarray(rows[o.column], dtype=float)
                     for o in objectives], axis=-1)


def non_dominated(values: np.ndarray) -> np.ndarray:
    """Indices of the rows of ``values`` (N, m), all minimised, that no other row dominates (no worse in
    every objective and better in one; identical rows do not dominate each other, so ties are all kept).
    Rows with a NaN are never on the front.  Sorted lexicographically by the objectives."""
    values = np.asarray(values, dtype=float)
    candidates = np.flatnonzero(np.all(np.isfinite(values), axis=1))
    order = candidates[np.lexsort(values[candidates].T[::-1])]  # by the first objective, then the next ...
    kept: list[int] = []
    front = np.empty((0, values.shape[1]))
    for i in order:  # a row is dominated only by rows before it in lexicographic order
        v = values[i]
        if front.shape[0] and np.any(np.all(front <= v, axis=1) & np.any(front < v, axis=1)):
            continue
        kept.append(i)
        front = np.vstack([front, v])
    return np.array(kept, dtype=np.int64)
