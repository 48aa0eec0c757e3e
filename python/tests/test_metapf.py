"""metapf from Python: the results are the Rust results to the bit, and bad
input raises a Python exception naming what was wrong.

The bit-for-bit checks compare with the Rust programs of the same checkout
(``target/release/paper-repro`` and ``target/release/arena``, built by
``cargo test --workspace --release`` or ``cargo build --release``); where
they are absent the check skips with a message.
"""

import json
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import metapf

ROOT = Path(__file__).resolve().parents[2]
RELEASE = ROOT / "target" / "release"


def rust_program(name):
    p = RELEASE / name
    if not p.exists():
        pytest.skip(f"{p} is not built (cargo build --release -p paper-repro -p metapf-arena)")
    return p


def records(path, drop=("wall_time_s", "cpu_s")):
    out = []
    for line in Path(path).read_text().splitlines():
        r = json.loads(line)
        for k in drop:
            r.pop(k, None)
        out.append(r)
    return out


def test_paper_repro_from_python_writes_the_rust_programs_records(tmp_path):
    """FastSLAM 2.0, DE-FastSLAM, MDE-FastSLAM 2.0 and EKF-SLAM of the quick
    config: every record equal to the Rust program's (timings aside)."""
    exe = rust_program("paper-repro")
    res = metapf.paper_repro("quick", tmp_path / "py", threads=2)
    subprocess.run(
        [exe, "--config", "quick", "--out", tmp_path / "rs", "--quiet", "--threads", "1"],
        check=True,
    )
    py, rs = records(tmp_path / "py" / "runs.jsonl"), records(tmp_path / "rs" / "runs.jsonl")
    assert len(py) == len(rs) > 0
    assert py == rs
    algs = {r["algorithm"] for r in py}
    assert {"FastSLAM 2.0", "MDE-FastSLAM 2.0"} <= algs
    assert "robot_rmse" in {k for t in res["tables"].values() for k in t} or res["tables"]


def test_arena_from_python_writes_the_rust_programs_records(tmp_path):
    """DE, MDE and PSO on BBOB and the sphere, and the UNGM and bearings-only
    filters: the same records as the Rust program's."""
    exe = rust_program("arena")
    cfg = ROOT / "arena" / "configs" / "quick.toml"
    res = metapf.arena(str(cfg), tmp_path / "py", threads=2)
    subprocess.run([exe, "--config", cfg, "--out", tmp_path / "rs", "--quiet"], check=True)
    for f in ("runs.jsonl", "filter.jsonl"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "rs" / f).read_bytes()
    assert "summary" in res["tables"]


def test_the_bootstrap_filter_is_the_rust_filter_to_the_bit(tmp_path):
    """The arena's plain UNGM filter run, redone from Python with its data
    and filter seeds: the RMSE (summed in the same order) is the same bits."""
    exe = rust_program("arena")
    cfg = ROOT / "arena" / "configs" / "quick.toml"
    subprocess.run([exe, "--config", cfg, "--out", tmp_path / "a", "--quiet"], check=True)
    runs = [json.loads(l) for l in (tmp_path / "a" / "filter.jsonl").read_text().splitlines()]
    plain = [r for r in runs if r["problem"] == "ungm" and r["optimizer"] == "plain filter"]
    assert plain
    for r in plain:
        xs, ys = metapf.simulate_model("ungm", 50, r["data_seed"])
        means = metapf.bootstrap_filter("ungm", ys, particles=100, seed=r["filter_seed"])
        s = 0.0
        for m, x in zip(means, xs):
            s += (m - x) ** 2
        assert math.sqrt(s / len(xs)) == r["rmse"]


def test_a_python_objective_gives_the_rust_functions_bits():
    """The sphere as a Python callable (summed in Rust's order) and metapf's
    own sphere give the same search, to the bit."""

    def sphere(x):
        s = 0.0
        for v in x:
            s += v * v
        return s

    bounds = [(-5.0, 5.0)] * 4
    opt = {"type": "de", "np": 20, "g_max": 10000}
    a = metapf.minimize("sphere", bounds, opt, seed=7, budget=20_000)
    b = metapf.minimize(sphere, bounds, opt, seed=7, budget=20_000)
    assert a["value"] == b["value"] and np.array_equal(a["x"], b["x"])
    assert np.array_equal(a["trace"], b["trace"])
    assert a["value"] < 1e-6 and a["evaluations"] <= 20_000


def test_fastslam2_from_python_is_deterministic_and_sane():
    log = metapf.simulate(preset="paper", seed=3, speed=4.0)
    assert log.control_steps > 0 and log.observation_epochs > 0
    a = metapf.run_slam(log, "fastslam2", particles=5, seed=1)
    b = metapf.run_slam(log, "fastslam2", particles=5, seed=1)
    s = metapf.log_summary(log)
    assert a["estimates"].shape == (s["truth"].shape[0], 3)
    assert a["robot_rmse"] == b["robot_rmse"] and np.array_equal(a["path"], b["path"])
    # eq. 22: the RMSE is the root mean square of the Euclidean errors
    assert math.isclose(a["robot_rmse"], math.sqrt(np.mean(a["pe"][:, 2] ** 2)), rel_tol=1e-12)
    mde = metapf.run_slam(
        log, "fastslam2", particles=5, seed=1, optimizer={"preset": "mde-fastslam2", "g_max": 3}
    )
    # the stage ran: generations at the scans, a result other than the plain filter's
    assert np.isfinite(mde["robot_rmse"]) and mde["generations"].max() == 3
    assert mde["robot_rmse"] != a["robot_rmse"]


def test_block_move_from_python_keeps_determinism_and_reports():
    log = metapf.simulate(preset="paper", seed=3, speed=4.0)
    move = {"lag": 3, "prior_jitter": 0.1}
    a = metapf.run_slam(log, "fastslam2", particles=5, seed=1, block_move=move)
    b = metapf.run_slam(log, "fastslam2", particles=5, seed=1, block_move=move)
    plain = metapf.run_slam(log, "fastslam2", particles=5, seed=1)
    assert a["robot_rmse"] == b["robot_rmse"] and a["robot_rmse"] != plain["robot_rmse"]
    s = a["block_move"]
    assert 0 < s["accepted"] <= s["proposed"] and plain["block_move"] is None
    with pytest.raises(ValueError, match="block_move.lag"):
        metapf.run_slam(log, "fastslam2", particles=5, seed=1, block_move={"lag": 0})


def test_bad_input_raises_and_names_it():
    with pytest.raises(ValueError, match="np"):
        metapf.optimizer({"type": "de", "np": 0})
    with pytest.raises(ValueError, match="unknown optimiser|sa"):
        metapf.optimizer("simulated-annealing-xyz")
    with pytest.raises(ValueError, match="speedd"):
        metapf.simulate(speedd=3.0)
    with pytest.raises(ValueError, match="bounds"):
        metapf.minimize("sphere", [1.0, 2.0])
    with pytest.raises(ValueError, match="model"):
        metapf.simulate_model("lorenz", 10, 1)

    class Boom(Exception):
        pass

    def f(x):
        raise Boom("from the objective")

    with pytest.raises(Boom, match="from the objective"):
        metapf.minimize(f, [(-1.0, 1.0)] * 2, {"type": "de", "np": 8, "g_max": 5}, budget=100)
    # the module still works afterwards
    assert metapf.minimize("sphere", [(-1.0, 1.0)] * 2, {"type": "de", "np": 8, "g_max": 5}, budget=100)["evaluations"] > 0


def cma_es(x0, lo, hi, seed):
    cma = pytest.importorskip("cma", reason="pycma is not installed (pip install cma)")
    sigma = 0.3 * max(h - l for l, h in zip(lo, hi))
    return cma.CMAEvolutionStrategy(
        list(x0), sigma, {"bounds": [list(lo), list(hi)], "seed": seed, "popsize": 6, "verbose": -9}
    )


class NevergradAskTell:
    """nevergrad's ask/tell as a batch: ``ask()`` asks ``batch`` candidates."""

    def __init__(self, x0, lo, hi, seed, batch=6):
        ng = pytest.importorskip("nevergrad", reason="nevergrad is not installed")
        p = ng.p.Array(init=np.asarray(x0, dtype=float)).set_bounds(
            np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        )
        p.random_state.seed(seed)
        self.opt = ng.optimizers.TwoPointsDE(parametrization=p, budget=10_000)
        self.batch, self.asked = batch, []

    def ask(self):
        self.asked = [self.opt.ask() for _ in range(self.batch)]
        return [c.value for c in self.asked]

    def tell(self, candidates, values):
        for c, v in zip(self.asked, values):
            self.opt.tell(c, float(v))


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_pycma_and_nevergrad_run_as_the_stage():
    """CMA-ES (pycma) as the optimiser stage of FastSLAM 2.0 and nevergrad's
    TwoPointsDE of the UNGM filter (pycma refuses a one-dimensional search,
    UNGM's genome): they move particles (the result is not the plain
    filter's), deterministically from the seed."""
    pytest.importorskip("cma", reason="pycma is not installed (pip install cma)")
    # a short, fast course and few particles: pycma builds a strategy per
    # particle and scan (about 8 ms each)
    log = metapf.simulate(preset="paper", seed=3, speed=8.0)
    plain = metapf.run_slam(log, "fastslam2", particles=2, seed=1)
    stage = metapf.AskTell(cma_es, generations=3, label="CMA-ES")
    a = metapf.run_slam(log, "fastslam2", particles=2, seed=1, optimizer=stage)
    b = metapf.run_slam(log, "fastslam2", particles=2, seed=1, optimizer=stage)
    assert np.isfinite(a["robot_rmse"]) and a["robot_rmse"] != plain["robot_rmse"]
    assert a["robot_rmse"] == b["robot_rmse"]
    assert a["optimizer"][-1]["evaluations"] > 0
    pytest.importorskip("nevergrad", reason="nevergrad is not installed")
    ng = metapf.AskTell(NevergradAskTell, generations=3, label="nevergrad TwoPointsDE")
    xs, ys = metapf.simulate_model("ungm", 10, 4)
    n1 = metapf.bootstrap_filter("ungm", ys, particles=20, seed=2, optimizer=ng)
    n2 = metapf.bootstrap_filter("ungm", ys, particles=20, seed=2, optimizer=ng)
    p = metapf.bootstrap_filter("ungm", ys, particles=20, seed=2)
    assert np.array_equal(n1, n2) and np.all(np.isfinite(n1)) and not np.array_equal(n1, p)


def test_a_failing_python_stage_raises_and_names_it():
    class Bad:
        def __init__(self, *a):
            pass

        def ask(self):
            return [[0.0, 1.0]]  # the UNGM genome has length 1

        def tell(self, c, v):
            pass

    xs, ys = metapf.simulate_model("ungm", 5, 4)
    with pytest.raises(ValueError, match="length 2"):
        metapf.bootstrap_filter("ungm", ys, particles=10, seed=2, optimizer=metapf.AskTell(Bad))

    def boom(*a):
        raise RuntimeError("factory broke")

    with pytest.raises(ValueError, match="factory broke"):
        metapf.bootstrap_filter("ungm", ys, particles=10, seed=2, optimizer=metapf.AskTell(boom))


# --- batch objectives, Python strategies, vectorised models -----------------

DE = {"type": "de", "np": 20, "g_max": 100_000, "f": 0.5, "cr": 0.9}


def test_a_batch_objective_is_one_call_per_generation_with_the_same_bits():
    calls = []

    def sphere_rows(x):
        calls.append(x.shape)
        return (x ** 2).sum(axis=1)

    bounds = [(-5, 5)] * 3
    # (without the exact exit, which counts the generations after a fixed
    # point without computing them)
    for opt in (dict(DE, exact_exit=False), {"preset": "mde-fastslam2", "exact_exit": False}, "pso", "ga"):
        calls.clear()
        one = metapf.minimize(lambda x: float((x ** 2).sum()), bounds, opt, seed=4, budget=4000)
        many = metapf.minimize(sphere_rows, bounds, opt, seed=4, budget=4000, batch=True)
        assert many["value"] == one["value"] and (many["x"] == one["x"]).all(), opt
        assert len(calls) == many["generations"] + 1, opt
        assert sum(n for n, _ in calls) == many["evaluations"], opt
        assert all(d == 3 for _, d in calls)


def test_a_bad_batch_objective_raises_and_names_it():
    with pytest.raises(ValueError, match=r"shape \(19,\) for 20 genomes"):
        metapf.minimize(lambda x: np.zeros(19), [(-1, 1)] * 2, DE, seed=1, budget=100, batch=True)
    with pytest.raises(ZeroDivisionError):
        metapf.minimize(lambda x: 1 / 0, [(-1, 1)] * 2, DE, seed=1, budget=100, batch=True)


def rand1(x, objectives, best, targets, r, f, rng):
    return x[r[:, 0]] + f[:, None] * (x[r[:, 1]] - x[r[:, 2]])


def test_a_python_strategy_gets_distinct_indices_and_its_mutants_are_used():
    seen = []

    def checked(x, objectives, best, targets, r, f, rng):
        np_, k = x.shape[0], r.shape[1]
        assert k == 3 and r.shape[0] == len(targets) == len(f)
        assert (np.sort(targets) == targets).all()
        for q, i in enumerate(targets):
            assert len(set(r[q])) == k and i not in r[q] and (r[q] < np_).all()
        assert objectives[best] == objectives.min()
        seen.append(len(targets))
        return rand1(x, objectives, best, targets, r, f, rng)

    bounds = [(-5, 5)] * 4
    m = metapf.minimize("sphere", bounds, dict(DE, strategy=metapf.Strategy(checked)), seed=2, budget=20_000)
    assert m["value"] < 1e-12, m["value"]
    assert seen and all(n == 20 for n in seen) and len(seen) == m["generations"]
    # a strategy whose mutant is the target itself never moves the population:
    # the best stays the initial population's, to the bit
    ident = metapf.Strategy(lambda x, o, b, t, r, f, rng: x[t], vectors=0)
    still = metapf.minimize("sphere", bounds, dict(DE, strategy=ident), seed=2, budget=2_000)
    initial = metapf.minimize("sphere", bounds, DE, seed=2, budget=20)
    assert initial["generations"] == 0
    assert still["value"] == initial["value"] and (still["x"] == initial["x"]).all()
    # in MDE, beside metapf's own strategies
    mde = {"type": "mde", "np": 20, "g_max": 300, "strategies": [
        {"strategy": {"type": "best/1"}}, {"strategy": metapf.Strategy(rand1, name="numpy rand/1")}]}
    a = metapf.minimize("rastrigin", bounds, mde, seed=3, budget=6000)
    b = metapf.minimize("rastrigin", bounds, mde, seed=3, budget=6000)
    assert a["value"] == b["value"] and a["strategy"] in ("DE/best/1", "numpy rand/1")


def test_a_failing_python_strategy_raises_its_exception():
    def broken(x, objectives, best, targets, r, f, rng):
        raise KeyError("no mutant today")

    with pytest.raises(KeyError, match="no mutant today"):
        metapf.minimize("sphere", [(-1, 1)] * 2, dict(DE, strategy=metapf.Strategy(broken)), seed=1, budget=200)
    with pytest.raises(ValueError, match=r"returned shape \(2, 2\) for 20 targets"):
        metapf.minimize(
            "sphere", [(-1, 1)] * 2, dict(DE, strategy=metapf.Strategy(lambda *a: np.zeros((2, 2)))), seed=1, budget=200
        )
    with pytest.raises(ValueError, match="made in Python"):
        metapf.optimizer('type = "de"\nstrategy = { type = "python", vectors = 3, label = "from a file" }')


def test_a_python_strategy_as_the_filter_stage():
    xs, ys = metapf.simulate_model("ungm", 20, 7)
    opt = {"type": "de", "np": 8, "g_max": 4, "strategy": metapf.Strategy(rand1)}
    a = metapf.bootstrap_filter("ungm", ys, particles=50, seed=1, optimizer=opt)
    b = metapf.bootstrap_filter("ungm", ys, particles=50, seed=1, optimizer=opt)
    assert a.shape == (20,) and np.isfinite(a).all() and (a == b).all()
    log = metapf.simulate(preset="paper", seed=1, loops=1)
    r = metapf.run_slam(log, "fastslam2", particles=3, seed=1, optimizer=dict(opt, np=6, g_max=2))
    assert np.isfinite(r["robot_rmse"])


class Gauss1:
    """x_t = a x_{t-1} + N(0, q), y_t = x_t + N(0, r), x_0 ~ N(0, 1):
    vectorised, with a numpy Kalman filter as the reference."""

    a, q, r = 0.9, 1.0, 0.5

    def initial(self, n, rng):
        return rng.normal(size=n)

    def transition(self, x, rng):
        return self.a * x + np.sqrt(self.q) * rng.normal(size=x.shape)

    def log_likelihood(self, x, y):
        return -0.5 * (y - x) ** 2 / self.r - 0.5 * np.log(2 * np.pi * self.r)

    def kalman(self, ys):
        m, p, means, ll = 0.0, 1.0, [], 0.0
        for t, y in enumerate(ys):
            if t > 0:
                m, p = self.a * m, self.a ** 2 * p + self.q
            s = p + self.r
            ll += -0.5 * (np.log(2 * np.pi * s) + (y - m) ** 2 / s)
            k = p / s
            m, p = m + k * (y - m), (1 - k) * p
            means.append((m, p))
        return np.array(means), ll


def test_a_vectorised_model_agrees_with_the_kalman_filter():
    model = Gauss1()
    rng = np.random.default_rng(11)
    x, ys = 0.0, []
    for t in range(40):
        x = rng.normal() if t == 0 else model.a * x + rng.normal()
        ys.append(x + np.sqrt(model.r) * rng.normal())
    exact, ll = model.kalman(ys)
    out = metapf.Filter(model, particles=20_000, seed=5).run(ys)
    # the weighted mean before resampling has variance about P / ESS
    z = (out["mean"] - exact[:, 0]) / np.sqrt(exact[:, 1] / out["ess"])
    assert np.abs(z).max() < 4.5, np.abs(z).max()
    # the log-likelihood estimate: relative variance ~ T / N here
    assert abs(out["log_likelihood"] - ll) < 0.3, (out["log_likelihood"], ll)
    again = metapf.Filter(model, particles=20_000, seed=5).run(ys)
    assert (again["mean"] == out["mean"]).all()
    other = metapf.Filter(model, particles=20_000, seed=6).run(ys)
    assert (other["mean"] != out["mean"]).any()


class Failing(Gauss1):
    def __init__(self, fail_at, how):
        self.fail_at, self.how, self.t = fail_at, how, -1

    def log_likelihood(self, x, y, t):
        ll = super().log_likelihood(x, y)
        if t == self.fail_at and self.how:
            how, self.how = self.how, None  # fails once
            if how == "raise":
                raise ArithmeticError("model broke")
            if how == "nan":
                ll = ll.copy()
                ll[7] = np.nan
            if how == "shape":
                ll = ll[:-1]
        return ll


@pytest.mark.parametrize(
    "how, error, match",
    [
        ("raise", ArithmeticError, "model broke"),
        ("nan", ValueError, "log_likelihood at step 3 returned NaN for particle 7"),
        ("shape", ValueError, r"log_likelihood at step 3 returned shape \(99,\) for 100 particles"),
    ],
)
def test_a_failing_vectorised_model_raises_and_leaves_the_filter_as_it_was(how, error, match):
    ys = [0.3, -0.1, 0.8, 1.2, 0.4, -0.6]
    ref = metapf.Filter(Gauss1(), particles=100, seed=2)
    f = metapf.Filter(Failing(3, how), particles=100, seed=2)
    for y in ys[:3]:
        ref.step(y)
        f.step(y)
    x_before, w_before = f.particles()
    with pytest.raises(error, match=match):
        f.step(ys[3])
    assert f.steps == 3
    x_after, w_after = f.particles()
    assert (x_after == x_before).all() and (w_after == w_before).all()
    for y in ys[3:]:
        ref.step(y)
        f.step(y)
    assert f.log_likelihood == ref.log_likelihood
    assert (f.particles()[0] == ref.particles()[0]).all()


def test_a_vectorised_model_with_a_state_vector_and_an_optimiser_stage():
    class Walk2:
        def initial(self, n, rng):
            return rng.normal(size=(n, 2))

        def transition(self, x, rng):
            return x + 0.3 * rng.normal(size=x.shape)

        def log_likelihood(self, x, y):
            return -0.5 * ((x - y) ** 2).sum(axis=1) / 0.1

    ys = np.cumsum(np.full((10, 2), 0.2), axis=0)
    plain = metapf.Filter(Walk2(), particles=200, seed=1).run(ys)
    assert plain["mean"].shape == (10, 2)
    assert np.abs(plain["mean"] - ys).max() < 0.5
    de = metapf.Filter(Walk2(), particles=30, seed=1, optimizer={"type": "de", "np": 6, "g_max": 3}).run(ys)
    assert de["mean"].shape == (10, 2)
    assert all(r is not None and r["evaluations"] > 0 for r in de["optimizer"])
    with pytest.raises(ValueError, match="resampler"):
        metapf.Filter(Walk2(), resampler="lottery").step(ys[0])
