"""suspension: robust control design and native-speed simulation of vehicle active suspensions.

The models, roads, delays and the closed-loop simulator of the thesis "Robust Control Design for
Vehicle Active Suspension Systems with Uncertainty", with the physics and the time stepping in
Rust (``suspension._native``) and everything else in Python.

    >>> import suspension as s
    >>> car = s.QuarterCar()
    >>> res = s.simulate(car, s.Passive(), s.roads.Bump(0.06, 5, 30), duration=3.0)
    >>> round(res.peak()["body_acceleration"], 2)
    3.11
"""

from . import controllers, delays, faults, interrupts, roads
from ._version import __version__
from .controllers import (
    FuzzyStateFeedback,
    ModeFeedback,
    OutputFeedback,
    Passive,
    SlidingMode,
    StateFeedback,
)
from .errors import (
    ControllerError,
    DelayError,
    DesignFileError,
    FileFormatError,
    ModelError,
    ResultFileError,
    RoadError,
    SettingsError,
    SimulationError,
    SuspensionError,
    SynthesisError,
    VehicleFileError,
)
from .faults import MarkovFaults
from .interrupts import interrupt
from .linear import StateSpace
from .models import Car, CarParameter, FullCar, HalfCar, QuarterCar, SampledMass, SinusoidalMass
from .results import BatchResult, ConstraintReport, SimulationResult
from .sim import batch_seed, simulate, simulate_batch

__all__ = [
    "__version__",
    "BatchResult",
    "ConstraintReport",
    "Car",
    "CarParameter",
    "ControllerError",
    "DelayError",
    "DesignFileError",
    "FileFormatError",
    "FullCar",
    "FuzzyStateFeedback",
    "MarkovFaults",
    "ModeFeedback",
    "OutputFeedback",
    "SlidingMode",
    "HalfCar",
    "ModelError",
    "Passive",
    "QuarterCar",
    "ResultFileError",
    "RoadError",
    "SampledMass",
    "SettingsError",
    "SimulationError",
    "SimulationResult",
    "SinusoidalMass",
    "StateFeedback",
    "StateSpace",
    "SuspensionError",
    "SynthesisError",
    "VehicleFileError",
    "batch_seed",
    "controllers",
    "delays",
    "faults",
    "interrupt",
    "interrupts",
    "roads",
    "simulate",
    "simulate_batch",
]

interrupts.install()
