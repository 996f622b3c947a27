"""The data an experiment returns: gamma rows, tables and figure data (no plotting here)."""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field

import numpy as np

TOLERANCE = 0.03
"""The reproduction's tolerance: a value within 3 % of the thesis's (relative) is reproduced."""

RMS_UNITS = {"acc": "m/s^2", "wk": "m/s^2", "stroke": "m", "tyre": "1"}
"""The units of the random-road RMS statistics: body acceleration (and its W_k weighting),
suspension stroke, relative dynamic tyre load (a ratio)."""


@dataclass
class Gamma:
    """One reproduced gamma: the thesis's value, ours, and the facts behind ours."""

    case: str
    thesis: float | None
    ours: float
    verified: bool
    hinf_norm: float | None = None
    note: str = ""  # the interpretation behind a difference, if any
    solver: str = ""  # the conic solver that solved it
    doc: str = ""  # the heading of docs/reproduction.md that explains a difference

    @property
    def rel_diff(self) -> float | None:
        if self.thesis is None or not math.isfinite(self.ours):
            return None
        return (self.ours - self.thesis) / self.thesis

    @property
    def status(self) -> str:
        """'unverified', 'no thesis value', 'outside' (beyond :data:`TOLERANCE`) or
        'reproduced'."""
        if not self.verified:
            return "unverified"
        if self.rel_diff is None:
            return "no thesis value"
        return "outside" if abs(self.rel_diff) > TOLERANCE else "reproduced"


@dataclass
class Table:
    """A thesis table (``id`` such as 'table_4_1') or one beyond it; rows are dicts."""

    id: str
    title: str
    columns: list[str]
    rows: list[dict]
    note: str = ""
    units: dict = field(default_factory=dict)  # column -> unit, for the headers
    tolerance: float | None = None  # on the relative differences (columns '*rel_diff')
    outside: str = ""  # why a value beyond the tolerance differs from the thesis's


@dataclass
class Series:
    label: str
    x: object
    y: object
    style: str = "line"  # 'line' or 'step'


@dataclass
class Panel:
    ylabel: str
    series: list[Series]
    xlabel: str = "time (s)"
    logx: bool = False
    logy: bool = False
    limits: tuple | None = None  # horizontal lines at +-limit, e.g. (1.0,) for |z2| <= 1


@dataclass
class Figure:
    """A thesis figure (``id`` such as 'fig_4_1'), possibly with several panels."""

    id: str
    title: str
    panels: list[Panel]
    note: str = ""


@dataclass
class ChapterResult:
    chapter: str
    title: str
    gammas: list[Gamma] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0
    doc: str = ""  # the heading of docs/reproduction.md with this chapter's notes


VERBOSE = False
"""When set (the command line does), each design prints a line and each Monte Carlo a
progress bar, so that a long reproduction shows where it is."""


def say(text: str) -> None:
    if VERBOSE:
        import sys

        print(text, file=sys.stderr, flush=True)


def gamma_of(
    case: str,
    thesis: float | None,
    design,
    note: str = "",
    with_norm: bool = True,
    doc: str = "",
) -> Gamma:
    """A Gamma row from a Design (the delay-free norm: the largest over vertices or modes;
    ``with_norm=False`` for a Markov jump design, whose loop frozen in a mode, an outage mode
    being the passive car, is not bounded by the jump system's gamma; ``doc``: the heading of
    docs/reproduction.md that explains a difference, when not the chapter's)."""
    norm = design.hinf_norm if with_norm else None
    if isinstance(norm, list | tuple):
        norm = max(norm) if norm else None
    ref = "" if thesis is None else f" (thesis {thesis:.4f})"
    say(f"  {case}: gamma {design.gamma:.4f}{ref}, solved in {design.solve_time:.1f} s")
    solver = str(design.settings.get("solver", ""))
    return Gamma(case, thesis, float(design.gamma), bool(design.verified), norm, note, solver, doc)


def response_panels(runs: dict, u_max: float | None = None) -> list[Panel]:
    """The thesis's bump-response panels from {label: SimulationResult}: each performance
    output, each constraint ratio (limit 1) and the applied force."""
    first = next(iter(runs.values()))
    panels = []
    for group, unit in (("z1", "m/s^2"), ("z2", ""), ("u_applied", "N")):
        for k, name in enumerate(first.names[group]):
            series = [Series(label, r.t, getattr(r, group)[:, k]) for label, r in runs.items()]
            label = name.replace("_", " ") + (f" ({unit})" if unit else "")
            limits = (
                (1.0,) if group == "z2" else ((u_max,) if group == "u_applied" and u_max else None)
            )
            panels.append(Panel(label, series, limits=limits))
    return panels


ON_CLUSTER = threading.local()
"""``ON_CLUSTER.value`` is set in the thread of a chapter that runs as a task on a Dask
cluster (``suspension reproduce --scheduler``): its Monte Carlo chunks then run as tasks of
their own on the cluster's workers. Per thread, as a worker may run two chapters at once."""


def monte_carlo(
    model, controller, road, duration, n, seed, faults=None, chunk=16, record_every=1, **kw
) -> list:
    """Per-run statistics of ``n`` runs on ``road`` re-seeded as run i: batch_seed(seed, i)
    (and ``faults`` likewise), in chunks: a list of dicts with the plain RMS of every output
    and of every force, ``peak_applied_force`` (N, the largest force acting on the plant,
    after faults and limits) and ``wk_body_acceleration``, the ISO 2631-1 W_k weighted RMS of
    the first performance
    output (a body or heave acceleration) at the rate of every ``record_every``-th output
    step: streamed by the core without a trace when that is every step, else weighed from
    the trace stored at that rate. On a cluster (:data:`ON_CLUSTER`) the chunks are tasks;
    the statistics are the same."""
    run = (model, controller, road, duration, seed, faults, record_every, kw)
    chunks = [(run, start, min(n, start + chunk)) for start in range(0, n, chunk)]
    if getattr(ON_CLUSTER, "value", False):
        from distributed import worker_client

        with worker_client() as client:
            parts = client.gather(client.map(_chunk_statistics, chunks, pure=False))
    else:
        from tqdm import tqdm

        label = f"  Monte Carlo, {type(controller).__name__}"
        bar = tqdm(chunks, desc=label, unit="chunk", disable=not VERBOSE, leave=False)
        parts = [_chunk_statistics(c) for c in bar]
    return [stats for part in parts for stats in part]


def _chunk_statistics(chunk: tuple) -> list:
    """The statistics of :func:`monte_carlo` for runs [start, stop) of ``chunk`` =
    (run, start, stop)."""
    from dataclasses import replace

    from ..analysis import weighted_rms
    from ..sim import batch_seed, simulate_batch

    (model, controller, road, duration, seed, faults, record_every, kw), start, stop = chunk
    idx = range(start, stop)
    roads = [replace(road, seed=batch_seed(seed, i)) for i in idx]
    fl = None if faults is None else [faults.with_seed(batch_seed(seed, i)) for i in idx]
    # W_k at the output step is streamed by the core (no trace); a trace decimated from a
    # finer step is weighed at its own rate, as stored
    streamed = record_every == 1
    runs = simulate_batch(
        model,
        controller,
        roads,
        duration,
        n_runs=len(roads),
        faults=fl,
        seed_runs=False,
        record_every=0 if streamed else record_every,
        wk_output=0 if streamed else None,
        **kw,
    )
    out = []
    for r in runs:
        stats = {**r.rms(), "peak_applied_force": max(r.peak(("u_applied",)).values(), default=0.0)}
        if streamed:
            (stats["wk_body_acceleration"],) = r.rms("wk").values()
        else:
            stats["wk_body_acceleration"] = weighted_rms(r.t, r.z1[:, 0])
        out.append(stats)
    return out


def response_summary(
    table_id: str, title: str, runs: dict, u_max: float | None = None, note: str = ""
) -> Table:
    """A table of the runs behind a figure ({label: SimulationResult}): peak and RMS of each
    body acceleration, the ISO 2631-1 W_k weighted RMS of the vertical one (over the run's
    duration), the largest constraint ratio ``|z2|`` (limit 1) and the peak applied force."""
    from ..analysis import weighted_rms

    first = next(iter(runs.values()))
    z1 = first.names["z1"]
    columns = ["case", *(f"peak_{n}" for n in z1), *(f"rms_{n}" for n in z1)]
    columns += [f"wk_rms_{z1[0]}", "max_constraint_ratio", "peak_force_N", "constraints_met"]
    rows = []
    for label, r in runs.items():
        peak, rms = r.peak(("z1",)), r.rms(("z1",))
        row = {"case": label}
        row.update({f"peak_{n}": peak[n] for n in z1})
        row.update({f"rms_{n}": rms[n] for n in z1})
        row[f"wk_rms_{z1[0]}"] = weighted_rms(r.t, r.z1[:, 0])
        row["max_constraint_ratio"] = max(r.peak(("z2",)).values())
        row["peak_force_N"] = float(np.max(np.abs(r.u_applied))) if r.u_applied.size else 0.0
        row["constraints_met"] = r.constraints_ok(u_max).limits_kept
        rows.append(row)
    text = "peak and RMS over the run; wk_rms: ISO 2631-1 W_k weighted (vertical)"
    units = {c: acceleration_unit(c) for c in columns if c.endswith("acceleration")}
    units.update(max_constraint_ratio="1", peak_force_N="N")
    note = f"{text}; {note}" if note else text
    return Table(table_id, title, columns, rows, note=note, units=units)


def acceleration_unit(name: str) -> str:
    """The unit of an acceleration output by its name: rad/s^2 for a pitch or roll, else
    m/s^2."""
    return "rad/s^2" if "pitch" in name or "roll" in name else "m/s^2"


def add_run(runs: dict, label: str, make, notes: list | None = None) -> None:
    """runs[label] = make(), unless the closed loop diverges (a baseline designed without the
    delay may not survive it): then a note says so and the run is left out."""
    from ..errors import SimulationError

    try:
        runs[label] = make()
    except SimulationError as e:
        if notes is not None:
            notes.append(f"{label}: diverged ({e}); left out of the figure.")


LQR_LABEL = "LQR baseline"
"""An LQR on ``|z1|^2`` + ``|z2|^2`` + ``|u/u_max|^2`` of the nominal plant (analysis.lqr_baseline),
designed without delay or uncertainty: the simple alternative every comparison carries."""
