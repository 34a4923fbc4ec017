"""Monte Carlo over road realisations and parameter sweeps, run locally or on Dask."""

from .execution import SCHEDULER_ENV, run_tasks, task_seed
from .montecarlo import (
    SWEEP_PARAMETERS, MonteCarloConfig, MonteCarloResult, SweepResult, parse_sweep, run_montecarlo, run_sweep,
    summarize,
)

__all__ = ["SCHEDULER_ENV", "run_tasks", "task_seed", "MonteCarloConfig", "MonteCarloResult", "run_montecarlo",
           "summarize", "SWEEP_PARAMETERS", "parse_sweep", "run_sweep", "SweepResult"]
