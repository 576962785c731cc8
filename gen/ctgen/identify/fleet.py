"""Identify, fleet: the logs of many arms of one model identified one by one, on this
process's threads or on Dask, and the arms that stand out from the fleet named
(``ctgen identify SPEC LOG.csv LOG.csv ... [--workers K | --scheduler tcp://HOST:PORT]``).

Every log is identified as ``ctgen identify`` identifies one
(:func:`ctgen.identify.identification.identify`: weighted least squares, and with
``physical`` the physically consistent set that ``-o`` writes), each on its own, by one
compiled regressor. The logs run as the chunks of a
:class:`ctgen.robustness.distributed.Runner`, so threads, a local Dask cluster and an
existing one give the same numbers bit for bit (one log's numbers never depend on where,
or beside what, it ran), in the logs' order.

What travels to a Dask worker, once per worker: a :class:`RegressorImage`, the compiled
Y_b's shared library as bytes (loaded by each process from a private temporary folder,
deleted once loaded: no shared file system, no compiler on the workers) with the spec, its
chain and its base parameters, pickled (a few kB for the UR5). The model itself cannot be
pickled (its compiled function is a ctypes handle); from the image it is rebuilt without
deriving or compiling anything (:func:`load`). The logs are read and differentiated here,
so that a bad file is refused, naming it, before anything runs, and travel as their
samples (a 10 s log of a 6-joint arm at 1 kHz: 2 MB).

The fleet's statistics, per base parameter, over the L logs: the median m and the spread
s = MAD_TO_SIGMA * median(|x - m|) (the median absolute deviation, scaled to be the
standard deviation of a normal fleet; unlike the standard deviation, a few odd arms do not
move it). An arm's deviation on a parameter is

    d = |x - m| / sqrt(std^2 + s^2),

x and std its estimate and standard deviation: how many times the scatter a healthy arm
would show (its own noise and the fleet's spread combined) its estimate lies from the
fleet's. Above ``outlier_sigma`` (OUTLIER_SIGMA by default) the parameter is named for that
arm. The denominator is at least SCALE_FLOOR times the largest |m| of the base
parameters, so that a fleet of identical arms with noise-free logs (s = 0, std of
rounding) gives deviations of rounding, never 0/0.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ctgen.build.host import CompiledFunction
from ctgen.common.errors import SpecError, UsageError
from ctgen.common.text import quoted
from ctgen.dynamics.base_parameters import BaseParameters
from ctgen.dynamics.chain import Chain
from ctgen.identify.identification import Identification, Model, Samples, identify, samples_from_csv
from ctgen.robustness import sweep
from ctgen.robustness.distributed import Cluster, Runner
from ctgen.spec.types import RobotSpec

#: An arm's base parameter is named when it lies more than this many combined standard
#: deviations from the fleet's median. A healthy arm's deviation is about normal: above 5
#: with probability 5.7e-7 (two-sided), so that a fleet of 100 UR5s (5200 base
#: parameters) raises a false alarm with probability 0.3 %; at 3 it would raise about 14.
#: And the spread of a small fleet is itself uncertain (the MAD of 9 normal arms is off by
#: more than 30 % half the time), which 5 leaves room for.
OUTLIER_SIGMA = 5.0
#: The MAD of normal data times this is their standard deviation (1 / Phi^-1(3/4)).
MAD_TO_SIGMA = 1.4826
#: Fewest logs of a fleet: with two, the median is their mean and neither can stand out.
MIN_LOGS = 3
#: Smallest scale of a deviation, relative to the largest |median| of the base parameters:
#: rounding (least squares of condition number c keep about 1e-16 c^2 of the values), far
#: below the standard deviation of any real log (5 s of a UR5 with 0.05 N m of torque noise:
#: 8e-5 to 2e-3, its largest |median| 4.6).
SCALE_FLOOR = 1e-9
#: The logs a folder given as DATA.csv holds.
LOG_PATTERN = "*.csv"


# -- the regressor on every worker -------------------------------------------------------


@dataclass(frozen=True)
class RegressorImage:
    """An identification model as data (picklable): what :func:`load` rebuilds it from.

    Attributes
    ----------
    spec : RobotSpec
    chain : Chain
    base : BaseParameters
    function : str
        C name of the compiled, mapped Y_b.
    chunk : int
        States per call of it.
    digest : str
        Of ``data``, naming the copy a process loads.
    data : bytes
        The shared library.
    """

    spec: RobotSpec
    chain: Chain
    base: BaseParameters
    function: str
    chunk: int
    digest: str
    data: bytes


class _SymbolInfo(ctypes.Structure):
    """dladdr's Dl_info."""

    _fields_ = [("dli_fname", ctypes.c_char_p), ("dli_fbase", ctypes.c_void_p),
                ("dli_sname", ctypes.c_char_p), ("dli_saddr", ctypes.c_void_p)]


def _library_file(function: CompiledFunction) -> Path:
    """The shared library a loaded compiled function lives in, as the dynamic loader names
    it (dladdr of its entry point): :func:`ctgen.build.host.compile_function` keeps no path."""
    loader = ctypes.CDLL(None)
    loader.dladdr.argtypes = [ctypes.c_void_p, ctypes.POINTER(_SymbolInfo)]
    info = _SymbolInfo()
    if not loader.dladdr(ctypes.cast(function._eval, ctypes.c_void_p), ctypes.byref(info)) or not info.dli_fname:
        raise RuntimeError(f"the dynamic loader does not know the library of {function.name}")
    return Path(os.fsdecode(info.dli_fname))


def regressor_image(model: Model) -> RegressorImage:
    """``model`` (:func:`ctgen.identify.identification.identification_model`) as an image."""
    data = _library_file(model.regressor).read_bytes()
    return RegressorImage(model.spec, model.chain, model.base, model.regressor.name, model.chunk,
                          hashlib.sha256(data).hexdigest(), data)


# One rebuilt model per process and library: a Dask worker keeps it across logs.
_LOADED: dict = {}
_LOADING = threading.Lock()  # the threads of this process load it once between them


def load(image: RegressorImage) -> Model:
    """The model of ``image`` in this process, rebuilt once (:func:`rebuilt`) and kept."""
    with _LOADING:
        if image.digest not in _LOADED:
            _LOADED[image.digest] = rebuilt(image)
        return _LOADED[image.digest]


def rebuilt(image: RegressorImage) -> Model:
    """The model of ``image``: the library's bytes written into a private temporary folder,
    loaded from there and deleted (a loaded library needs no file), the rest as it came."""
    compiled = CompiledFunction(sweep.private_library(image.data, image.function, "ctgen-fleet-"), image.function)
    return Model(image.spec, image.chain, image.base, compiled, image.chunk)


# -- one log, wherever it runs -----------------------------------------------------------


@dataclass(frozen=True)
class LogJob:
    """One log to identify: ``source`` its path as given (messages), its samples, and
    whether the physically consistent set is solved for too."""

    source: str
    samples: Samples
    physical: bool


@dataclass(frozen=True)
class Refusal:
    """A log :func:`identify` refused, as data: a SpecError does not survive pickling
    (its constructor takes three arguments, its ``args`` one)."""

    source: str
    field: str
    problem: str


def identify_log(model: Model, job: LogJob) -> Identification | Refusal:
    """The task of one log: :func:`ctgen.identify.identification.identify` of its samples,
    or why it was refused."""
    try:
        return identify(model, job.samples, job.source, physical=job.physical)
    except SpecError as error:
        return Refusal(error.source, error.field, error.problem)


# -- the logs -----------------------------------------------------------------------------


def log_paths(arguments: list[str]) -> list[Path]:
    """The logs of DATA.csv arguments: each a file, or a folder of LOG_PATTERN files (sorted
    by name, not recursive).

    Raises
    ------
    UsageError
        A folder without logs, fewer than MIN_LOGS in all, or two logs of one file stem
        (the report and ``-o`` name each log by it).
    """
    paths = []
    for argument in arguments:
        folder = Path(argument)
        if folder.is_dir():
            found = sorted(p for p in folder.glob(LOG_PATTERN) if p.is_file())
            if not found:
                raise UsageError(f"DATA.csv {quoted(argument)}: a folder without {LOG_PATTERN} files")
            paths += found
        else:
            paths.append(folder)
    if len(paths) < MIN_LOGS:
        raise UsageError(f"DATA.csv: {len(paths)} logs; a fleet needs at least {MIN_LOGS} (with two, neither can "
                         "stand out from their median), a single log is identified alone")
    stems = {}
    for path in paths:
        if path.stem in stems:
            raise UsageError(f"DATA.csv: two logs named {quoted(path.stem)} ({quoted(str(stems[path.stem]))} and "
                             f"{quoted(str(path))}): the report and -o name each log by its file name")
        stems[path.stem] = path
    return paths


def read_logs(paths: list[Path], n: int, cutoff: float | None, physical: bool) -> list[LogJob]:
    """Every log read and differentiated (:func:`ctgen.identify.identification.samples_from_csv`).

    Raises
    ------
    SpecError
        The first log that breaks the rules, named.
    """
    return [LogJob(str(path), samples_from_csv(path, n, cutoff), physical) for path in paths]


# -- the fleet's statistics ---------------------------------------------------------------


def robust_spread(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The median and the spread (MAD_TO_SIGMA times the median absolute deviation) of
    each column of ``values``, shape (L, n_b): each shape (n_b,), in the parameters' units."""
    median = np.median(values, axis=0)
    return median, MAD_TO_SIGMA * np.median(np.abs(values - median), axis=0)


def deviations(values: np.ndarray, std: np.ndarray, median: np.ndarray, spread: np.ndarray) -> np.ndarray:
    """|x - m| / sqrt(std^2 + s^2) (module docstring), shape (L, n_b), of estimates
    ``values`` and standard deviations ``std``, shape (L, n_b), from the fleet's median
    ``median`` and spread ``spread``, shape (n_b,); the scale at least SCALE_FLOOR times
    the largest |median| (and 1e-300)."""
    floor = SCALE_FLOOR * max(float(np.max(np.abs(median))), 1e-300)
    scale = np.maximum(np.sqrt(std ** 2 + spread ** 2), floor)
    return np.abs(values - median) / scale


def outliers(deviation: np.ndarray, logs: list[str], names: list[str], limit: float) -> list[dict]:
    """The (log, base parameter) pairs whose deviation, shape (L, n_b), is above ``limit``:
    ``{"log", "parameter", "sigma"}``, log by log in their order, each log's largest first."""
    out = []
    for log, row in zip(logs, deviation):
        for j in sorted(np.flatnonzero(row > limit), key=lambda j: -row[j]):
            out.append({"log": log, "parameter": names[j], "sigma": float(row[j])})
    return out


@dataclass
class Fleet:
    """What ``ctgen identify`` found of a fleet.

    Attributes
    ----------
    robot : str
    logs : list of str
        The logs' file names, in order.
    results : list of Identification
        Each log's, in the same order.
    median, spread : numpy.ndarray, shape (n_b,)
        The fleet's, per base parameter (its unit).
    deviation : numpy.ndarray, shape (L, n_b)
        Each log's deviation from the median (combined standard deviations).
    outlier_sigma : float
    where : str
        Where the logs ran (:attr:`ctgen.robustness.distributed.Cluster.label`).
    seconds : float
        Wall time of the identifications.
    """

    robot: str
    logs: list
    results: list
    median: np.ndarray
    spread: np.ndarray
    deviation: np.ndarray
    outlier_sigma: float
    where: str
    seconds: float

    @property
    def names(self) -> list[str]:
        return self.results[0].names

    @property
    def outliers(self) -> list[dict]:
        return outliers(self.deviation, self.logs, self.names, self.outlier_sigma)

    def to_dict(self) -> dict:
        """JSON-ready: ``robot``, ``fleet`` (``logs``, ``outlier_sigma``, ``mad_to_sigma``,
        ``scale_floor``, ``base_parameters``: {name, expression, median, spread}), ``logs``
        (per log: ``log``, its identification as ``ctgen identify --json`` writes it less the
        robot, ``deviation`` by base parameter) and ``outliers`` ({log, parameter, sigma})."""
        first = self.results[0]
        logs = []
        for log, result, row in zip(self.logs, self.results, self.deviation):
            entry = {"log": log, **{k: v for k, v in result.to_dict().items() if k != "robot"}}
            entry["deviation"] = dict(zip(self.names, map(float, row)))
            logs.append(entry)
        return {
            "robot": self.robot,
            "fleet": {"logs": len(self.logs), "outlier_sigma": self.outlier_sigma, "mad_to_sigma": MAD_TO_SIGMA,
                      "scale_floor": SCALE_FLOOR,
                      "base_parameters": [{"name": n, "expression": e, "median": float(m), "spread": float(s)}
                                          for n, e, m, s in zip(first.names, first.expressions, self.median,
                                                                self.spread)]},
            "logs": logs,
            "outliers": self.outliers,
        }

    def text(self) -> str:
        first, count = self.results[0], len(self.logs)
        log_width = max(len("log"), *(len(log) for log in self.logs))
        width = max(len("name"), *(len(n) for n in self.names))
        rate = 60 * count / self.seconds if self.seconds > 0 else float("inf")
        rows = [f"{self.robot}: a fleet of {count} logs, {len(self.names)} base parameters each; identified on "
                f"{self.where} in {self.seconds:.3g} s, {rate:.3g} logs per minute",
                f"  {'log':<{log_width}} {'samples':>8} {'condition':>10}  torque residual RMS per joint"]
        for log, result in zip(self.logs, self.results):
            rows.append(f"  {log:<{log_width}} {result.samples:>8} {result.condition_number:>10.4g}  "
                        + ", ".join(f"{r:.4g}" for r in result.residual_rms))
        rows.append(f"fleet: per base parameter the median and the spread, {MAD_TO_SIGMA} times the median absolute "
                    "deviation (a normal fleet's standard deviation, which a few odd arms do not move)")
        rows.append(f"  {'name':<{width}} {'median':>13} {'spread':>11} {'rel. spread':>11}  combination")
        with np.errstate(divide="ignore", invalid="ignore"):
            relative = np.where(self.median != 0, 100 * self.spread / np.abs(self.median), np.inf)
        for n, e, m, s, r in zip(self.names, first.expressions, self.median, self.spread, relative):
            rows.append(f"  {n:<{width}} {m:>13.6g} {s:>11.3g} {r:>10.3g}%  {e}")
        rows.append(f"outliers: a log's base parameter x more than {self.outlier_sigma:g} sigma from the fleet's "
                    "median, sigma = sqrt(std^2 + spread^2): what a healthy arm scatters by, its own noise (std) "
                    "and the fleet's spread combined")
        found = self.outliers
        index = {n: j for j, n in enumerate(self.names)}
        log_index = {log: k for k, log in enumerate(self.logs)}
        for item in found:
            k, j = log_index[item["log"]], index[item["parameter"]]
            result = self.results[k]
            rows.append(f"  {item['log']:<{log_width}} {item['parameter']:<{width}} {item['sigma']:>8.3g} sigma: "
                        f"{result.values[j]:.6g} against the fleet's {self.median[j]:.6g} (std {result.std[j]:.3g}, "
                        f"spread {self.spread[j]:.3g})")
        odd = list(dict.fromkeys(item["log"] for item in found))
        if odd:
            named = [sum(item["log"] == log for item in found) for log in odd]
            rows.append(f"{len(odd)} of {count} logs stand out: " + ", ".join(
                f"{log} ({k} base parameter{'s' if k > 1 else ''})" for log, k in zip(odd, named)))
        else:
            rows.append(f"no log stands out: every base parameter of every log within {self.outlier_sigma:g} sigma "
                        "of the fleet's median")
        return "\n".join(rows)


def fleet_of(robot: str, logs: list[str], results: list[Identification], outlier_sigma: float, where: str,
             seconds: float) -> Fleet:
    """The fleet's statistics (module docstring) of each log's identification."""
    values = np.array([r.values for r in results])
    std = np.array([r.std for r in results])
    median, spread = robust_spread(values)
    return Fleet(robot, logs, results, median, spread, deviations(values, std, median, spread), outlier_sigma,
                 where, seconds)


def identify_fleet(model: Model, jobs: list[LogJob], cluster: Cluster = Cluster(),
                   outlier_sigma: float = OUTLIER_SIGMA) -> Fleet:
    """Identify every log of ``jobs`` where ``cluster`` says, and the fleet's statistics.

    Raises
    ------
    SpecError
        The first log (in order) that :func:`identify` refused.
    UsageError
        A Dask cluster that cannot be reached.
    """
    if not (outlier_sigma > 0 and np.isfinite(outlier_sigma)):
        raise UsageError(f"--outlier-sigma: must be a positive number, got {outlier_sigma}")
    with Runner(regressor_image(model), cluster, load=load) as runner:
        start = time.perf_counter()  # from the cluster's connection on: the rate of the identifications
        results = runner.map(identify_log, jobs, f"identifying {len(jobs)} logs")
        seconds = time.perf_counter() - start
    for result in results:
        if isinstance(result, Refusal):
            raise SpecError(result.source, result.field, result.problem)
    return fleet_of(model.spec.name, [Path(job.source).name for job in jobs], results, outlier_sigma,
                    cluster.label, seconds)
