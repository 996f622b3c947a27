"""``suspension simulate``: a car (the thesis's or one's own) on a road, passive and under a
gain or a saved design, one run or a Monte Carlo of ``--runs`` roads, printed as a table or
written as CSV or JSON."""

from __future__ import annotations

import dataclasses
import json
import math
import sys

from .. import roads
from ..controllers import Passive, StateFeedback
from ..errors import SettingsError
from ..linear import StateSpace
from ..models import STROKE_LIMIT, TYRE_ROWS
from ..sim import DT, DURATION, simulate_batch
from . import inputs
from .arguments import finite_number, gain, non_negative_number, positive_integer, positive_number

FORMATS = ("table", "csv", "json")
"""The output formats: a table to read, the runs' statistics as CSV, everything as JSON (strict:
a value that is not a finite number, such as the spread of a single run, is null)."""

USES = ("stroke_limit", "tyre_rows")
"""The vehicle file's settings a run uses (its mass ranges only to check a design's)."""

OFF_CERTIFICATE = "OFF-CERTIFICATE"
"""The word that marks, in every output, a design run on a car it was not solved for."""


def add(sub) -> None:
    """Adds the ``simulate`` command to the subparsers ``sub``."""
    sim = sub.add_parser("simulate", help="simulate a car on a road; print RMS and peaks")
    inputs.add_vehicle(sim)
    sim.add_argument("--design", metavar="JSON", help="a saved design: its law, limit and plant")
    sim.add_argument(
        "--on-vehicle",
        action="store_true",
        help="run the --design on the car of --vehicle or --model even where it was solved for "
        "another car or settings: off its certificate, and said so in every output",
    )
    _add_road(sim)
    sim.add_argument(
        "--runs", type=positive_integer, default=1, help="runs, each on its own road seed"
    )
    sim.add_argument(
        "--threads", type=positive_integer, help="worker threads (all cores by default)"
    )
    sim.add_argument(
        "--duration", type=positive_number, default=DURATION, help=f"s (default {DURATION:g})"
    )
    sim.add_argument(
        "--dt", type=positive_number, default=DT, help=f"output step, s (default {DT:g})"
    )
    sim.add_argument(
        "--delay", type=non_negative_number, help="constant actuator delay, s (0.02 is 20 ms)"
    )
    sim.add_argument("--thesis-delay", action="store_true", help="d(t) = 1 + 4|sin t| ms")
    sim.add_argument("--gain", help="state-feedback gain K: 'k1,k2,...' (rows split by ';')")
    sim.add_argument("--u-max", type=positive_number, help="actuator force limit, N")
    sim.add_argument(
        "--stroke-limit",
        type=positive_number,
        help=f"m (the vehicle file's, or {STROKE_LIMIT:g})",
    )
    sim.add_argument("--format", choices=FORMATS, default="table")
    sim.add_argument("--progress", action="store_true")
    sim.set_defaults(func=run)


def _add_road(sim) -> None:
    """Adds the road's options to the ``simulate`` parser ``sim``: their defaults are the
    library's roads' own (the sine and random roads' speed aside, which they require)."""
    sim.add_argument("--road", choices=["bump", "sine", "random", "spatial"], default="bump")
    bump = inputs.BUMP
    sim.add_argument(
        "--height", type=finite_number, help=f"bump height, m (default {bump['height']:g})"
    )
    sim.add_argument(
        "--length", type=positive_number, help=f"bump length, m (default {bump['length']:g})"
    )
    sim.add_argument(
        "--speed-kmh",
        type=positive_number,
        help=f"vehicle speed, km/h (default {bump['speed_kmh']:g} on a bump, "
        f"{inputs.DEFAULT_SPEED_KMH:g} on the other roads)",
    )
    sim.add_argument("--grade", default="C", help="road grade letter (random roads)")
    sim.add_argument(
        "--grades",
        choices=list(inputs.GRADES),
        default="iso",
        help="grade convention: ISO 8608 classes A-H (default), or the thesis's B-E (one class "
        "rougher than ISO's letters: the thesis's C is 64e-6 m^3, ISO's C 256e-6 m^3)",
    )
    sim.add_argument(
        "--g-q", type=positive_number, help="road roughness G_q(n0), m^3 (overrides --grade)"
    )
    random = {f.name: f.default for f in dataclasses.fields(roads.RandomRoad)}
    sim.add_argument("--convention", choices=["psd", "thesis"], default=random["convention"])
    sim.add_argument(
        "--seed",
        type=int,
        default=random["seed"],
        help=f"road seed (run i: batch_seed(seed, i); default {random['seed']})",
    )


def _batches(args, design, plant, road, delay, limits) -> dict:
    """The passive and the controlled runs, by label."""
    common = dict(
        duration=args.duration,
        dt=args.dt,
        n_runs=args.runs,
        threads=args.threads,
        record_every=0,
        errors="return",
        progress=args.progress,
        **limits,
    )
    if delay is not None:
        common["delay"] = delay
    if design is not None:
        law = design.controller() if args.u_max is None else design.controller(u_max=args.u_max)
        run = dict(road=road, plant=plant, **common)
        return {
            "passive": design.simulate_batch(controller=Passive(), **run),
            "controlled": design.simulate_batch(controller=law, **run),
        }
    laws = {"passive": Passive()}
    if args.gain is not None:
        laws["controlled"] = StateFeedback(gain(args.gain), u_max=args.u_max)
    return {label: simulate_batch(plant, law, road, **common) for label, law in laws.items()}


def run(args) -> int:
    """Runs ``suspension simulate``."""
    if args.design is not None and args.gain is not None:
        raise SettingsError("--gain: a design brings its own law; give --design or --gain")
    design = inputs.design(args.design)
    model, file_settings = inputs.vehicle(args, default=None if design else "quarter")
    off_certificate = _certificate(args, design, model, file_settings)
    if off_certificate is not None:
        print(f"suspension: warning: {OFF_CERTIFICATE}: {off_certificate}", file=sys.stderr)
    plant = model if model is not None else design.plant
    if isinstance(plant, list):
        raise SettingsError(
            "--design: a design over several vertex plants needs --model or --vehicle"
        )
    road = inputs.road(args, inputs.kind_of(plant))
    delay = inputs.delay(args)
    limits = inputs.given_once("stroke_limit", args.stroke_limit, file_settings)
    if "tyre_rows" in file_settings:
        limits["tyre_rows"] = file_settings["tyre_rows"]
    batches = _batches(args, design, model, road, delay, limits)
    for batch in batches.values():
        if len(batch.failed) == len(batch):
            raise batch.failed[0]
    settings = _settings(args, design, plant, road, delay, limits)
    settings["off_certificate"] = None if design is None else off_certificate is not None
    if off_certificate is not None and args.format == "table":
        print(f"{OFF_CERTIFICATE}: {off_certificate}")
    {"table": _print_table, "csv": _write_csv, "json": _write_json}[args.format](
        batches, settings, args
    )
    return 0


def _certificate(args, design, model, file_settings: dict) -> str | None:
    """Why the run's design is off its certificate on the car given (None: it is on it, or
    there is no design); a SettingsError when it is off and ``--on-vehicle`` is not given,
    or when a setting of the vehicle file cannot be used."""
    car_given = args.vehicle is not None or args.model is not None
    if args.on_vehicle and (design is None or not car_given):
        raise SettingsError(
            "--on-vehicle: runs a --design on the car of --vehicle or --model; give both"
        )
    if design is None:
        why = "a run holds the car at its nominal masses; a --design checks them against its own"
        inputs.refuse_unused(file_settings, USES, "simulate", why)
        return None
    overridden = _overridden(args, design)
    if model is None:
        return overridden
    option = "--vehicle" if args.vehicle is not None else "--model"
    reason = inputs.off_certificate(design, args.design, model, file_settings, option)
    if reason is not None and not args.on_vehicle:
        raise SettingsError(f"{reason}; give --on-vehicle to run it there anyway, off-certificate")
    return "; ".join(r for r in (reason, overridden) if r is not None) or None


def _overridden(args, design) -> str | None:
    """What an option changes of the design's certified loop (its law's force limit, its
    stroke normalisation), None when nothing: the run is then off its certificate."""
    changes = []
    if args.u_max is not None and args.u_max != design.controller().u_max:
        changes.append(
            f"--u-max {args.u_max:g} N replaces the design's {design.controller().u_max}"
        )
    limit = design.settings.get("stroke_limit")
    if args.stroke_limit is not None and args.stroke_limit != limit:
        changes.append(f"--stroke-limit {args.stroke_limit:g} m replaces the design's {limit}")
    return "; ".join(changes) or None


def _settings(args, design, plant, road, delay, limits) -> dict:
    """Every setting of the run, as JSON values."""
    params = getattr(plant, "params", None)
    return {
        "plant": {"model": type(plant).__name__, "parameters": params},
        "road": {"kind": type(road).__name__, **dataclasses.asdict(road)},
        "duration": args.duration,
        "dt": args.dt,
        "delay": None if delay is None else repr(delay),
        "runs": args.runs,
        "seed": args.seed,
        "u_max": _u_max(args, design),
        **_normalisation(limits, design, plant),
        "design": None
        if design is None
        else {"file": args.design, "theorem": design.theorem, "gamma": design.gamma},
    }


def _normalisation(limits: dict, design, plant) -> dict:
    """The stroke limit and tyre rows the runs' z2 is normalised by (none for a StateSpace,
    which is normalised by its author): the options', the design's, or the defaults."""
    if isinstance(plant, StateSpace):
        return {}
    defaults = {"stroke_limit": STROKE_LIMIT, "tyre_rows": TYRE_ROWS[0]}
    design_settings = {} if design is None else design.settings
    return {
        name: limits.get(name, design_settings.get(name, default))
        for name, default in defaults.items()
    }


def _u_max(args, design) -> float | None:
    """The force limit the runs are held to: ``--u-max``, or the design's."""
    if args.u_max is not None or design is None:
        return args.u_max
    return design.settings.get("u_max")


def _run_statistics(batch) -> list[dict]:
    rows = []
    for i, result in enumerate(batch):
        row = {"run": i, "seed": batch.seeds[i]}
        if i in batch.failed:
            rows.append({**row, "error": str(result)})
            continue
        rows.append({**row, "rms": result.rms(), "peak": result.peak()})
    return rows


def _summary(batch) -> dict:
    frame = batch.summary()
    out: dict = {}
    for (statistic, channel), row in frame.iterrows():
        out.setdefault(statistic, {})[channel] = {k: float(v) for k, v in row.items()}
    return out


def _json_value(value):
    """``value`` with every float that is not finite (the spread of a single run, a failed
    run's statistic) written as None, so that the output is strict JSON."""
    if isinstance(value, dict):
        return {k: _json_value(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_value(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _write_json(batches, settings, args) -> None:
    statistics = {
        label: {"summary": _summary(batch), "runs": _run_statistics(batch)}
        for label, batch in batches.items()
    }
    report = _json_value({"settings": settings, "statistics": statistics})
    json.dump(report, sys.stdout, indent=1, allow_nan=False)
    sys.stdout.write("\n")


def _write_csv(batches, settings, args) -> None:
    import pandas as pd  # imported when asked for: pandas costs the import of suspension

    frames = [batch.to_frame().reset_index() for batch in batches.values()]
    for label, frame in zip(batches, frames):
        frame.insert(0, "law", label)
    pd.concat(frames, ignore_index=True).to_csv(sys.stdout, index=False)


def _table(rows: list[tuple[str, list[float]]], headers: list[str]) -> str:
    width = max(len(r[0]) for r in rows) + 2
    cols = [max(12, len(h)) + 2 for h in headers]
    lines = [f"{'channel':<{width}}" + "".join(f"{h:>{c}}" for h, c in zip(headers, cols))]
    for name, values in rows:
        lines.append(f"{name:<{width}}" + "".join(f"{v:>{c}.5g}" for v, c in zip(values, cols)))
    return "\n".join(lines)


def _print_table(batches, settings, args) -> None:
    plant, road = settings["plant"]["model"], settings["road"]["kind"]
    runs = f"{args.runs} runs of " if args.runs > 1 else ""
    print(f"{plant} on {road}: {runs}{args.duration:g} s at dt = {args.dt:g} s")
    if args.road in ("random", "spatial") and args.g_q is None:
        g_q = settings["road"]["g_q"]
        print(f"road grade {args.grade} ({args.grades} convention): G_q(n0) = {g_q:g} m^3")
    if settings["delay"] is not None:
        print(f"actuator delay: {settings['delay']}")
    if settings["design"] is not None:
        d = settings["design"]
        print(f"design: {d['theorem']} from {d['file']}, gamma = {d['gamma']:.6g}")
    # one run: its RMS and peak; a Monte Carlo: the medians over the runs
    quantity, suffix = ("50%", " median") if args.runs > 1 else ("mean", "")
    headers, columns = [], []
    for label, batch in batches.items():
        summary = batch.summary()
        for statistic, title in (("rms", "RMS"), ("peak", "peak")):
            headers.append(f"{title}{suffix} {label}")
            columns.append(summary.loc[statistic][quantity].to_dict())
    names = list(columns[0])
    print(_table([(n, [c[n] for c in columns]) for n in names], headers))
    for label, batch in batches.items():
        if batch.failed:
            print(f"{label}: {len(batch.failed)} of {len(batch)} runs failed: {batch.failed}")
    print(_constraints_line(batches, settings["u_max"], args.runs))


def _constraints_line(batches, u_max, runs: int) -> str:
    met = {
        label: sum(
            r.constraints_ok(u_max).limits_kept
            for i, r in enumerate(batch)
            if i not in batch.failed
        )
        for label, batch in batches.items()
    }
    limits = "constraints |z2| <= 1" + (f", |u| <= {u_max:g} N" if u_max else "")
    if runs == 1:
        verdicts = (f"{k} {'met' if v else 'VIOLATED'}" for k, v in met.items())
        return limits + ": " + ", ".join(verdicts)
    return limits + " met in: " + ", ".join(f"{k} {v} of {runs} runs" for k, v in met.items())
