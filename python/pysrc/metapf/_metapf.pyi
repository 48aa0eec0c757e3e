"""Type stubs of the Rust half of metapf (JSON text in and out; the
package's functions in ``metapf`` wrap these with numpy arrays)."""

from os import PathLike
from typing import Any, Callable, List, Optional, Sequence, Tuple, Union

__version__: str

class Log:
    """A SLAM log (simulated or recorded), held by Rust."""

    @property
    def control_steps(self) -> int: ...
    @property
    def observation_epochs(self) -> int: ...
    def summary_json(self) -> str: ...

def simulate(
    map: Optional[Union[str, PathLike]] = None,
    preset: str = "paper",
    overrides: str = "{}",
    seed: int = 0,
) -> Log: ...
def run_slam(
    log: Log,
    algorithm: str = "fastslam2",
    config: str = "{}",
    stage: Optional[Callable[..., Any]] = None,
    stage_generations: int = 5,
    stage_label: str = "ask/tell",
    strategies: Sequence[Callable[..., Any]] = (),
) -> str: ...
def optimizer_json(spec: str, strategies: Sequence[Callable[..., Any]] = ()) -> str: ...
def minimize(
    objective: Union[str, Callable[..., Any]],
    bounds: str,
    optimizer: str,
    seed: int,
    budget: int,
    batch: bool = False,
    strategies: Sequence[Callable[..., Any]] = (),
) -> str: ...
def simulate_model(model: str, steps: int, seed: int) -> str: ...
def bootstrap_filter(
    model: str,
    ys: str,
    particles: int,
    seed: int,
    optimizer: Optional[str] = None,
    stage: Optional[Callable[..., Any]] = None,
    stage_generations: int = 5,
    stage_label: str = "ask/tell",
    strategies: Sequence[Callable[..., Any]] = (),
) -> str: ...

class Filter:
    """The generic filter on a vectorised Python model adaptor."""

    def __init__(
        self,
        adaptor: Any,
        d: int,
        particles: int,
        seed: int,
        resampler: str = "systematic",
        ess_threshold: float = 0.5,
        optimizer: Optional[str] = None,
        weight_update: Optional[str] = None,
        stage: Optional[Callable[..., Any]] = None,
        stage_generations: int = 5,
        stage_label: str = "ask/tell",
        strategies: Sequence[Callable[..., Any]] = (),
    ) -> None: ...
    def step(self, y: List[float]) -> str: ...
    @property
    def steps(self) -> int: ...
    @property
    def log_likelihood(self) -> float: ...
    @property
    def dim(self) -> int: ...
    def particles(self) -> Optional[Tuple[List[float], List[float]]]: ...

def paper_repro(
    config: str,
    out: Union[str, PathLike],
    threads: Optional[int] = None,
    runs: Optional[int] = None,
    seed: Optional[int] = None,
    map: Optional[str] = None,
) -> str: ...
def arena(
    config: str,
    out: Union[str, PathLike],
    threads: Optional[int] = None,
    exe: Optional[Union[str, PathLike]] = None,
) -> str: ...
