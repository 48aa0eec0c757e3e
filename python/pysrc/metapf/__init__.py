"""metapf: metaheuristic-augmented particle filters, from Python.

The Rust library does the work (the interpreter is released while it runs);
this module turns its results into numpy arrays and dicts. Every number is
the Rust result to the bit for the same seed.

    >>> import metapf
    >>> log = metapf.simulate(preset="paper", seed=3)
    >>> r = metapf.run_slam(log, "fastslam2", particles=10, seed=1)
    >>> r["estimates"].shape[1]
    3

Functions:

- :func:`simulate` a SLAM log on the built-in map or a map file;
  :func:`run_slam` FastSLAM 1.0/2.0, EKF-SLAM or the smoother on it, with an
  optional optimiser stage;
- :func:`simulate_model`, :func:`bootstrap_filter`: the generic filter on the
  model library (UNGM, linear-Gaussian, bearings-only);
- :class:`Filter`: the generic filter on a vectorised Python model
  (``initial``, ``transition``, ``log_likelihood`` on all particles at once);
- :func:`minimize`: metapf's optimisers (DE, MDE, PSO, GA) on a plain function
  (one call per genome, or one per generation with ``batch=True``);
- :class:`Strategy`: a mutation strategy for metapf's DE written in numpy;
- :func:`optimizer`: an optimiser config (preset name, TOML, dict) checked;
- :func:`paper_repro`, :func:`arena`: the reproduction of the paper and the
  strategy arena, with their outputs on disk, tables read back.
"""

from __future__ import annotations

import csv
import inspect
import json
import os
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _metapf
from ._metapf import Log

__version__ = _metapf.__version__

__all__ = [
    "Log",
    "AskTell",
    "Strategy",
    "Filter",
    "simulate",
    "log_summary",
    "run_slam",
    "optimizer",
    "minimize",
    "simulate_model",
    "bootstrap_filter",
    "paper_repro",
    "arena",
    "read_csv",
]

class AskTell:
    """A Python ask/tell optimiser as the optimiser stage.

    ``factory(x0, lower, upper, seed)`` is called for each particle at each
    step with the particle's genome, the stage's search box (lists) and a
    seed from the particle's own stream, and returns an object with
    ``ask()`` (a list of candidate genomes) and ``tell(candidates, values)``
    (the objectives, to minimise): the interface of pycma's
    ``CMAEvolutionStrategy``; nevergrad's optimisers fit through a small
    adaptor. Each of ``generations`` rounds asks once, evaluates every
    candidate in Rust (clamped into the box) and tells the values; the
    particle ends on the best genome seen, its start included.

        >>> import cma
        >>> def cma_es(x0, lo, hi, seed):
        ...     return cma.CMAEvolutionStrategy(x0, 0.3 * max(h - l for l, h in zip(lo, hi)),
        ...         {"bounds": [lo, hi], "seed": seed, "popsize": 8, "verbose": -9})
        >>> stage = metapf.AskTell(cma_es, generations=5, label="CMA-ES")  # doctest: +SKIP
    """

    def __init__(self, factory: Callable[..., Any], generations: int = 5, label: str = "ask/tell"):
        if not callable(factory):
            raise TypeError("factory: expected a callable factory(x0, lower, upper, seed)")
        self.factory = factory
        self.generations = int(generations)
        self.label = str(label)


class Strategy:
    """A mutation strategy for metapf's DE, written in numpy: one call per
    generation for all the targets that use it.

    ``mutate(x, objectives, best, targets, r, f, rng)`` gets the population
    ``x`` (NP x D), its ``objectives`` (NP, lower is better), the row of the
    best vector ``best``, the rows being mutated ``targets`` (m,), the
    random-vector rows the engine drew for each (``r``, m x ``vectors``:
    ``r[q, 0]`` is target q's ``x_r1``, all distinct and different from the
    target), each target's scale factor ``f`` (m,) and a numpy
    ``Generator`` seeded from the search's stream; it returns the m mutants
    (m x D). metapf then applies crossover (eq. 15), repair (eq. 16) and
    selection (eq. 17) as for its own strategies.

    Use it in place of a strategy table in an optimiser spec, e.g.
    ``{"type": "de", "np": 20, "strategy": metapf.Strategy(rand1)}``, or in
    an MDE's ``strategies`` list. DE/rand/1 (eq. 10)::

        def rand1(x, objectives, best, targets, r, f, rng):
            return x[r[:, 0]] + f[:, None] * (x[r[:, 1]] - x[r[:, 2]])

    An exception, or a result of the wrong shape, ends the run: it is raised
    again when the run returns.
    """

    def __init__(self, mutate: Callable[..., Any], vectors: int = 3, name: str = "Python strategy"):
        if not callable(mutate):
            raise TypeError("mutate: expected a callable mutate(x, objectives, best, targets, r, f, rng)")
        if int(vectors) < 0:
            raise ValueError(f"vectors: {vectors} is negative")
        self.mutate = mutate
        self.vectors = int(vectors)
        self.name = str(name)

    def _call(self, x, objectives, best, targets, r, f, seed):
        out = self.mutate(x, objectives, int(best), targets, r, f, np.random.default_rng(seed))
        return np.ascontiguousarray(out, dtype=np.float64)


OptimizerSpec = Union[None, str, Mapping[str, Any], AskTell]


def _with_strategies(spec: OptimizerSpec) -> tuple:
    """The spec as text, every :class:`Strategy` in it replaced by its
    placeholder, and the strategies' callables by slot."""
    found: list = []

    def walk(v: Any) -> Any:
        if isinstance(v, Strategy):
            found.append(v._call)
            return {"type": "python", "vectors": v.vectors, "label": v.name, "slot": len(found) - 1}
        if isinstance(v, Mapping):
            return {k: walk(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [walk(x) for x in v]
        return v

    if isinstance(spec, Mapping):
        return json.dumps(walk(dict(spec))), found
    return str(spec), found


def optimizer(spec: OptimizerSpec) -> Optional[dict]:
    """An optimiser config as a dict, checked by metapf.

    ``spec`` is a preset name (``"de-fastslam"``, ``"mde-fastslam2"``,
    ``"pso"``, ``"ga"``, ``"de-mc"``, ``"none"``), TOML text, or a dict of
    the config's fields (``{"type": "de", "np": 20, ...}``). ``None`` gives
    ``None`` (no optimiser stage). A bad config raises ``ValueError`` naming
    the field.
    """
    if spec is None:
        return None
    text, strategies = _with_strategies(spec)
    return json.loads(_metapf.optimizer_json(text, strategies))


def simulate(
    map: Optional[Union[str, os.PathLike]] = None,
    preset: str = "paper",
    seed: int = 0,
    **overrides: Any,
) -> Log:
    """Simulates a SLAM log.

    ``map``: a ``.mat`` file or a ``*_landmarks.csv`` file (with its
    ``*_waypoints.csv`` beside it); ``None`` is the built-in map.
    ``preset``: the simulator preset (``"paper"``, ``"bailey-default"``);
    ``overrides``: simulator fields replacing the preset's (``speed=4.0``,
    ``loops=2``, ...). ``seed`` is the data seed.
    """
    return _metapf.simulate(
        None if map is None else os.fspath(map), preset, json.dumps(overrides), int(seed)
    )


def log_summary(log: Log) -> dict:
    """The truth and map of a log as arrays: ``truth`` (K x 3: x, y and the
    heading, NaN where the fix has none), ``landmarks`` (L x 2 or ``None``)
    and ``initial_pose``."""
    s = json.loads(log.summary_json())
    truth = np.array(
        [[x, y, np.nan if h is None else h] for x, y, h in s["truth"]], dtype=float
    ).reshape(-1, 3)
    lm = s["landmarks"]
    return {
        "truth": truth,
        "landmarks": None if lm is None else np.array(lm, dtype=float).reshape(-1, 2),
        "initial_pose": np.array(s["initial_pose"], dtype=float),
    }


_ARRAYS = (
    "estimates",
    "path",
    "pe",
    "landmark_pe",
    "nees",
    "ess_before_resample",
    "unique_after_resample",
    "pose_spread",
    "generations",
    "map",
    "distinct_ancestors",
)


def run_slam(
    log: Log,
    algorithm: str = "fastslam2",
    particles: int = 10,
    seed: int = 0,
    optimizer: OptimizerSpec = None,
    **config: Any,
) -> dict:
    """Runs a SLAM estimator on ``log``.

    ``algorithm``: ``"fastslam1"``, ``"fastslam2"``, ``"ekf-slam"``,
    ``"smoother"``, ``"causal-smoother"``. ``optimizer``: the optimiser
    stage of FastSLAM 2.0 (see :func:`optimizer`). Other keywords are fields
    of metapf's ``SlamConfig`` (``ess_threshold``, ``resampler``,
    ``association``, ``weight_update``, ...). An :class:`AskTell` is a
    Python optimiser as the stage.

    Returns a dict: ``robot_rmse``, ``landmark_rmse`` (floats), ``estimates``
    (K x 3 poses at the truth fixes), ``path`` (the pose after every event),
    ``pe`` (K x 3: ``|ex|``, ``|ey|``, Euclidean, eq. 22), ``nees``, ``ess_before_resample``,
    ``unique_after_resample``, ``pose_spread``, ``generations``,
    ``distinct_ancestors`` (path degeneracy: mean distinct ancestors 1–50
    scans back), ``common_ancestor_lag`` (per scan, NaN beyond 50), ``map``
    (estimated landmarks), ``landmark_estimates`` (per true landmark, NaN
    where never observed), the optimiser reports and the rest of metapf's
    ``RunResult``.
    """
    cfg = dict(config)
    cfg["particles"] = int(particles)
    cfg["seed"] = int(seed)
    stage = optimizer if isinstance(optimizer, AskTell) else None
    strategies: list = []
    if optimizer is not None and stage is None:
        text, strategies = _with_strategies(optimizer)
        cfg["optimizer"] = json.loads(_metapf.optimizer_json(text, strategies))
    if stage is None:
        text = _metapf.run_slam(log, algorithm, json.dumps(cfg), strategies=strategies)
    else:
        text = _metapf.run_slam(
            log, algorithm, json.dumps(cfg), stage.factory, stage.generations, stage.label
        )
    r = json.loads(text)
    for k in _ARRAYS:
        if k in r:
            r[k] = np.array([np.nan if v is None else v for v in r[k]] if k == "nees" else r[k], dtype=float)
    if "common_ancestor_lag" in r:
        r["common_ancestor_lag"] = np.array(
            [np.nan if v is None else v for v in r["common_ancestor_lag"]], dtype=float
        )
    for k in ("robot_rmse", "landmark_rmse"):
        r[k] = np.nan if r[k] is None else float(r[k])
    r["landmark_estimates"] = np.array(
        [[np.nan, np.nan] if p is None else p for p in r["landmark_estimates"]], dtype=float
    ).reshape(-1, 2)
    return r


Objective = Union[str, Callable[[np.ndarray], float]]


def minimize(
    objective: Objective,
    bounds: Sequence[Sequence[float]],
    optimizer: OptimizerSpec = "de-fastslam",
    seed: int = 0,
    budget: int = 10_000,
    batch: bool = False,
) -> dict:
    """Minimises ``objective`` over the box ``bounds`` (``[(lo, hi), ...]``)
    with one of metapf's population optimisers, for at most ``budget``
    evaluations (the initial population included); the optimiser's own
    ``g_max`` applies too.

    ``objective``: ``"sphere"``, ``"rosenbrock"``, ``"rastrigin"``,
    ``"ackley"`` (metapf's, in Rust), or a Python callable taking a 1-D
    numpy array and returning a float. With ``batch=True`` the callable
    takes an n x D array of genomes and returns their n values: one call per
    generation (the same search, to the bit, as one call per genome). An
    exception raised by the callable ends the search and is raised again
    here. ``optimizer`` may hold a :class:`Strategy`.

    Returns ``x`` (array), ``value``, ``evaluations``, ``generations``,
    ``trace`` (best value after each generation, array), ``strategy`` and
    ``selected_at`` (MDE).
    """
    b = np.asarray(bounds, dtype=float)
    if b.ndim != 2 or b.shape[1] != 2:
        raise ValueError(f"bounds: expected (lo, hi) pairs, got an array of shape {b.shape}")
    if callable(objective) and batch:
        g = objective

        def call_batch(x: np.ndarray) -> np.ndarray:
            return np.ascontiguousarray(g(x), dtype=np.float64)

        obj: Any = call_batch
    elif callable(objective):
        f = objective

        def call(x: list) -> float:
            return float(f(np.asarray(x, dtype=float)))

        obj = call
    else:
        obj = str(objective)
    text, strategies = _with_strategies(optimizer)
    r = json.loads(
        _metapf.minimize(
            obj, json.dumps(b.tolist()), text, int(seed), int(budget), bool(batch), strategies
        )
    )
    r["x"] = np.array(r["x"], dtype=float)
    r["trace"] = np.array(r["trace"], dtype=float)
    return r


def simulate_model(model: str, steps: int, seed: int) -> tuple:
    """Simulates ``steps`` steps of ``"ungm"``, ``"linear-gaussian"`` or
    ``"bearings-only"`` (the library's defaults) from data seed ``seed``;
    returns ``(xs, ys)`` as arrays (bearings-only: ``xs`` is steps x 4)."""
    s = json.loads(_metapf.simulate_model(model, int(steps), int(seed)))
    return np.array(s["xs"], dtype=float), np.array(s["ys"], dtype=float)


def bootstrap_filter(
    model: str,
    ys: Sequence[float],
    particles: int = 1000,
    seed: int = 0,
    optimizer: OptimizerSpec = None,
) -> np.ndarray:
    """The bootstrap filter of ``model`` (as in :func:`simulate_model`) on
    observations ``ys``, with an optional optimiser stage; returns the
    filter mean after each step (bearings-only: steps x 2, the mean
    position)."""
    ys = np.asarray(ys, dtype=float)
    if ys.ndim != 1:
        raise ValueError(f"ys: expected a 1-D array, got shape {ys.shape}")
    if isinstance(optimizer, AskTell):
        text = _metapf.bootstrap_filter(
            model,
            json.dumps(ys.tolist()),
            int(particles),
            int(seed),
            None,
            optimizer.factory,
            optimizer.generations,
            optimizer.label,
        )
    else:
        opt, strategies = (None, []) if optimizer is None else _with_strategies(optimizer)
        text = _metapf.bootstrap_filter(
            model, json.dumps(ys.tolist()), int(particles), int(seed), opt, strategies=strategies
        )
    means = json.loads(text)
    return np.array(means, dtype=float)


class _ModelAdaptor:
    """What the Rust filter calls: the user's model with numpy generators
    seeded from the step's key, float64 arrays back, and ``t`` passed to the
    methods that take it."""

    def __init__(self, model: Any, scalar_state: bool, scalar_obs: bool):
        for m in ("initial", "transition", "log_likelihood"):
            if not callable(getattr(model, m, None)):
                raise TypeError(f"model: no method {m}(...) (a model has initial(n, rng), transition(x, rng), log_likelihood(x, y))")
        self.model = model
        self.scalar_state = scalar_state
        self.scalar_obs = scalar_obs
        self.takes_t = {
            m: "t" in inspect.signature(getattr(model, m)).parameters
            for m in ("transition", "log_likelihood")
        }

    def _states(self, a: Any) -> np.ndarray:
        a = np.asarray(a, dtype=np.float64)
        return np.ascontiguousarray(a.reshape(-1, 1) if self.scalar_state and a.ndim == 1 else a)

    def _x(self, x: np.ndarray) -> np.ndarray:
        return x[:, 0] if self.scalar_state else x

    def initial(self, n: int, seed: int) -> np.ndarray:
        return self._states(self.model.initial(int(n), np.random.default_rng(seed)))

    def transition(self, t: int, x: np.ndarray, seed: int) -> np.ndarray:
        kw = {"t": t} if self.takes_t["transition"] else {}
        return self._states(self.model.transition(self._x(x), np.random.default_rng(seed), **kw))

    def log_likelihood(self, t: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        kw = {"t": t} if self.takes_t["log_likelihood"] else {}
        y = float(y[0]) if self.scalar_obs else y
        return np.ascontiguousarray(self.model.log_likelihood(self._x(x), y, **kw), dtype=np.float64)


class Filter:
    """The generic particle filter on a vectorised Python model, in the
    style of ``particles``: the model has

    - ``initial(n, rng)``: n draws of x_0 (an array of n, or n x D);
    - ``transition(x, rng)``: x_t for every row of x_{t-1};
    - ``log_likelihood(x, y)``: log p(y | x) for every row (an array of n);

    each optionally with a keyword ``t`` (the step, from 0). ``rng`` is a
    numpy ``Generator`` seeded from the filter's stream, so a run depends
    on ``seed`` alone. metapf does the rest: weights (log-sum-exp),
    resampling (``resampler``, when the ESS falls below ``ess_threshold``
    times N), the optional optimiser stage (``optimizer``: a spec as for
    :func:`optimizer`, or an :class:`AskTell`; it moves the whole state
    vector) and the diagnostics.

    A model that raises, returns NaN or an array of the wrong shape raises
    here (``ValueError`` naming the method, the step and the particle, or
    the model's own exception), and the filter stays as it was before that
    step.

        >>> class Ar1:
        ...     def initial(self, n, rng): return rng.normal(size=n)
        ...     def transition(self, x, rng): return 0.9 * x + rng.normal(size=x.shape)
        ...     def log_likelihood(self, x, y): return -0.5 * ((y - x) / 0.5) ** 2
        >>> f = metapf.Filter(Ar1(), particles=500, seed=1)
        >>> out = f.run([0.1, 0.4, -0.2])
        >>> out["mean"].shape
        (3,)
    """

    def __init__(
        self,
        model: Any,
        particles: int = 1000,
        seed: int = 0,
        dim: Optional[int] = None,
        resampler: str = "systematic",
        ess_threshold: float = 0.5,
        optimizer: OptimizerSpec = None,
        weight_update: Optional[str] = None,
    ):
        if dim is None:
            probe = np.asarray(model.initial(1, np.random.default_rng(0)), dtype=float)
            dim = 1 if probe.ndim <= 1 else int(probe.shape[1])
            scalar = probe.ndim <= 1
        else:
            scalar = False
        self._scalar = scalar
        self._dim = int(dim)
        self._model = model
        self._args = (int(particles), int(seed), str(resampler), float(ess_threshold))
        self._optimizer = optimizer
        self._weight_update = weight_update
        self._inner = None

    def _make(self, scalar_obs: bool) -> Any:
        adaptor = _ModelAdaptor(self._model, self._scalar, scalar_obs)
        n, seed, resampler, ess = self._args
        opt = self._optimizer
        if isinstance(opt, AskTell):
            return _metapf.Filter(
                adaptor, self._dim, n, seed, resampler, ess, None, self._weight_update,
                opt.factory, opt.generations, opt.label,
            )
        text, strategies = (None, []) if opt is None else _with_strategies(opt)
        return _metapf.Filter(
            adaptor, self._dim, n, seed, resampler, ess, text, self._weight_update,
            strategies=strategies,
        )

    def step(self, y: Any) -> dict:
        """One step on observation ``y`` (a float, or an array): returns
        ``t``, ``ess``, ``resampled``, ``unique_ancestors``,
        ``log_likelihood_increment``, ``mean`` (the weighted mean before
        resampling) and the optimiser's report."""
        arr = np.atleast_1d(np.asarray(y, dtype=np.float64))
        if arr.ndim != 1:
            raise ValueError(f"y: expected a float or a 1-D array, got shape {arr.shape}")
        if self._inner is None:
            self._inner = self._make(np.ndim(y) == 0)
        r = json.loads(self._inner.step(arr.tolist()))
        r["mean"] = np.array(r["mean"], dtype=float)
        if self._scalar:
            r["mean"] = float(r["mean"][0])
        return r

    def run(self, ys: Any) -> dict:
        """Steps through ``ys`` (an array of T, or T x k); returns arrays
        ``mean`` (T, or T x D), ``ess``, ``resampled``,
        ``unique_ancestors`` and the final ``log_likelihood``."""
        reports = [self.step(y) for y in np.asarray(ys, dtype=np.float64)]
        out = {
            k: np.array([r[k] for r in reports])
            for k in ("mean", "ess", "resampled", "unique_ancestors", "log_likelihood_increment")
        }
        out["optimizer"] = [r["optimizer"] for r in reports]
        out["log_likelihood"] = self.log_likelihood
        return out

    @property
    def steps(self) -> int:
        """Steps taken."""
        return 0 if self._inner is None else self._inner.steps

    @property
    def log_likelihood(self) -> float:
        """log p(y_0, ..., y_t), the running estimate."""
        return 0.0 if self._inner is None else self._inner.log_likelihood

    def particles(self) -> Optional[tuple]:
        """``(x, log_w)``: the particles after the last step (N, or N x D)
        and their normalised log-weights; ``None`` before the first step."""
        p = None if self._inner is None else self._inner.particles()
        if p is None:
            return None
        x = np.array(p[0], dtype=float).reshape(-1, self._dim)
        return (x[:, 0] if self._scalar else x), np.array(p[1], dtype=float)


def read_csv(path: Union[str, os.PathLike]) -> dict:
    """A CSV table as a dict of columns (numbers as float arrays, the rest
    as lists of strings)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    cols: dict = {}
    for name in rows[0].keys() if rows else []:
        vals = [r[name] for r in rows]
        try:
            cols[name] = np.array([float(v) if v != "" else np.nan for v in vals])
        except ValueError:
            cols[name] = vals
    return cols


def _tables(out: str) -> dict:
    return {
        os.path.splitext(n)[0]: read_csv(os.path.join(out, n))
        for n in sorted(os.listdir(out))
        if n.endswith(".csv")
    }


def paper_repro(
    config: str = "paper",
    out: Union[str, os.PathLike] = "results",
    threads: Optional[int] = None,
    runs: Optional[int] = None,
    seed: Optional[int] = None,
    map: Optional[str] = None,
) -> dict:
    """Runs a paper-repro experiment (a built-in config name or a TOML file)
    into ``out``, exactly as the ``paper-repro`` program does (the same
    files); returns ``out``, the job counts, the elapsed time and
    ``tables``: every CSV table of the output as a dict of columns."""
    r = json.loads(
        _metapf.paper_repro(config, os.fspath(out), threads, runs, seed, map)
    )
    r["tables"] = _tables(r["out"])
    return r


def arena(
    config: str = "default",
    out: Union[str, os.PathLike] = "arena-results",
    threads: Optional[int] = None,
    exe: Optional[str] = None,
) -> dict:
    """Runs an arena comparison (``"default"`` or a TOML file) into ``out``
    as the ``arena`` program does; COCO's logs (``coco_logs``) need the path
    of the ``arena`` program, ``exe``. Returns ``out`` and ``tables`` (the
    output's CSV tables as dicts of columns)."""
    d = _metapf.arena(config, os.fspath(out), threads, exe)
    return {"out": d, "tables": _tables(d)}
