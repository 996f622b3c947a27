"""The ``suspension`` command line.

suspension simulate --model quarter --road bump
suspension simulate --model half --road random --grade C --speed-kmh 25 --duration 100
suspension simulate --model half --road random --grade C --grades thesis --delay 0.005
suspension simulate --model quarter --road bump --gain="-26.1,3888.6,-5262,-200.3" --u-max 1500
suspension model --model half
suspension reproduce [--chapter 4|all] [--out DIR] [--quick]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from . import delays, roads
from .controllers import Passive, StateFeedback
from .errors import ControllerError, SuspensionError
from .models import FullCar, HalfCar, QuarterCar
from .sim import simulate

MODELS = {"quarter": QuarterCar, "half": HalfCar, "full": FullCar}

# the thesis's bump for each model (Sections 4.4, 3.2.3 and a full-car analogue)
DEFAULT_BUMPS = {"quarter": (0.06, 5.0, 30.0), "half": (0.1, 2.0, 10.0), "full": (0.1, 2.0, 10.0)}


def _gain(text: str) -> np.ndarray:
    """'k11,k12,...;k21,...' -> a matrix (rows separated by ';')."""
    try:
        rows = [[float(v) for v in row.split(",")] for row in text.split(";")]
    except ValueError as e:
        raise ControllerError(
            f"gain: expected comma-separated numbers, rows split by ';', got {text!r}"
        ) from e
    if len({len(r) for r in rows}) != 1:
        raise ControllerError(f"gain: expected rows of equal length, got {text!r}")
    return np.array(rows)


VALUE_OPTIONS = ("--gain",)
"""Options whose value may start with '-' (a gain's first entry): argparse would read
``--gain -26.1,...`` as two options, so the value is joined to it first."""


def _joined(argv: list[str]) -> list[str]:
    """``argv`` with ``--gain VALUE`` written ``--gain=VALUE``."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] in VALUE_OPTIONS and i + 1 < len(argv):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def _road(args) -> object:
    if args.road == "bump":
        h, length, v = DEFAULT_BUMPS[args.model]
        return roads.Bump(
            args.height if args.height is not None else h,
            args.length if args.length is not None else length,
            args.speed_kmh if args.speed_kmh is not None else v,
        )
    speed = args.speed_kmh if args.speed_kmh is not None else 25.0
    if args.road == "sine":
        return roads.SineSum(speed_kmh=speed if args.model != "quarter" else None)
    g_q = args.g_q if args.g_q is not None else GRADES[args.grades](args.grade)
    if args.road == "random":
        return roads.RandomRoad(
            g_q,
            speed,
            args.seed,
            convention=args.convention,
            independent_tracks=args.model == "full",
        )
    return roads.SpatialRandomRoad(g_q, speed, args.seed, independent_tracks=args.model == "full")


def _delay(args):
    if args.delay is not None:
        return delays.Constant(args.delay)
    if args.thesis_delay:
        return delays.Sinusoidal(1e-3, 4e-3, 1, absolute=True)  # Section 3.2.3: 1 + 4|sin t| ms
    return None


GRADES = {"iso": roads.iso8608, "thesis": roads.thesis_grade}
"""Road grade letters to G_q(n0): ISO 8608's classes A-H, or the thesis's grades B-E (one ISO
class rougher: the thesis's C is ISO's B, 64e-6 m^3)."""


def _table(rows: list[tuple[str, list[float]]], headers: list[str]) -> str:
    width = max(len(r[0]) for r in rows) + 2
    cols = [max(12, len(h)) + 2 for h in headers]
    lines = [f"{'channel':<{width}}" + "".join(f"{h:>{c}}" for h, c in zip(headers, cols))]
    for name, values in rows:
        lines.append(f"{name:<{width}}" + "".join(f"{v:>{c}.5g}" for v, c in zip(values, cols)))
    return "\n".join(lines)


def cmd_simulate(args) -> int:
    model = MODELS[args.model]()
    road = _road(args)
    delay = _delay(args)
    common = dict(
        duration=args.duration,
        dt=args.dt,
        delay=delay,
        record_every=0,
        stroke_limit=args.stroke_limit,
        progress=args.progress,
    )
    laws = {"passive": Passive()}
    if args.gain is not None:
        laws["controlled"] = StateFeedback(_gain(args.gain), u_max=args.u_max)
    runs = {label: simulate(model, law, road, **common) for label, law in laws.items()}
    print(f"{type(model).__name__} on {road}, {args.duration:g} s at dt = {args.dt:g} s")
    if args.road in ("random", "spatial") and args.g_q is None:
        print(f"road grade {args.grade} ({args.grades} convention): G_q(n0) = {road.g_q:g} m^3")
    if delay is not None:
        print(f"actuator delay: {delay}")
    headers, columns = [], []
    for label, res in runs.items():
        headers += [f"RMS {label}", f"peak {label}"]
        columns += [res.rms(), res.peak()]
    names = list(columns[0])
    rows = [(n, [c[n] for c in columns]) for n in names]
    print(_table(rows, headers))
    ok = {label: res.constraints_ok(args.u_max) for label, res in runs.items()}
    print(
        "constraints |z2| <= 1"
        + (f", |u| <= {args.u_max:g} N" if args.u_max else "")
        + ": "
        + ", ".join(f"{k} {'met' if v else 'VIOLATED'}" for k, v in ok.items())
    )
    return 0


def cmd_model(args) -> int:
    model = MODELS[args.model]()
    ss = model.state_space(stroke_limit=args.stroke_limit)
    np.set_printoptions(precision=5, suppress=False, linewidth=160)
    print(repr(model))
    for name in ("A", "B", "B1", "C1", "D1", "C2", "D2"):
        print(f"{name} =\n{getattr(ss, name)}")
    eig = np.linalg.eigvals(ss.A)
    freqs = sorted({round(abs(e.imag) / (2 * np.pi), 4) for e in eig if e.imag > 0})
    print("passive damped natural frequencies (Hz):", ", ".join(f"{f:g}" for f in freqs))
    loads = getattr(model, "static_tyre_loads", None) or model.static_tyre_load
    print("static tyre load(s) (N):", loads())
    return 0


def cmd_reproduce(args) -> int:
    import time

    from . import report
    from .experiments import base, run_chapter, selected, store

    base.VERBOSE = True
    if args.update_docs:
        try:
            report.generated_section(Path(args.update_docs))
        except (OSError, ValueError) as e:
            print(f"suspension: error: --update-docs: {e}", file=sys.stderr)
            return 2
    chapters = selected(args.chapter)
    partial = report.begin(args.out)
    store.FOLDER = partial / report.DESIGNS
    start = time.perf_counter()
    results = []
    for ch in chapters:
        print(f"chapter {ch}: designing and simulating ...", flush=True)
        res = run_chapter(ch, quick=args.quick, seed=args.seed)
        print(
            f"chapter {ch}: {len(res.gammas)} gammas, {len(res.tables)} tables, "
            f"{len(res.figures)} figures in {res.seconds:.1f} s",
            flush=True,
        )
        results.append(res)
    wall = time.perf_counter() - start
    report.write(results, partial, wall, args.quick)
    out = report.finish(partial, args.out)
    index = out / "index.html"
    for res in results:
        for g in res.gammas:
            diff = "" if g.rel_diff is None else f"{100 * g.rel_diff:+.2f} %"
            thesis = "" if g.thesis is None else f"{g.thesis:.4f}"
            print(f"  {g.case:<52} thesis {thesis:>9}  ours {g.ours:9.4f}  {diff}")
    counts = store.COUNTS
    print(
        f"designs: {counts['solved']} solved, {counts['reused']} reused from an interrupted run"
        + (f", {counts['repeated']} posed twice and solved once" if counts["repeated"] else "")
    )
    print(f"report: {index} (wall time {wall:.1f} s)")
    if args.update_docs:
        report.update_docs(Path(args.update_docs), (out / "numbers.md").read_text())
        print(f"numbers section of {args.update_docs} regenerated")
    if args.screenshot:
        png = report.screenshot(index, out / "screenshot.png")
        print(f"screenshot: {png}")
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="suspension", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    sim = sub.add_parser("simulate", help="simulate a model on a road; print RMS and peaks")
    sim.add_argument("--model", choices=list(MODELS), default="quarter")
    sim.add_argument("--road", choices=["bump", "sine", "random", "spatial"], default="bump")
    sim.add_argument("--height", type=float, help="bump height, m")
    sim.add_argument("--length", type=float, help="bump length, m")
    sim.add_argument("--speed-kmh", type=float, help="vehicle speed, km/h")
    sim.add_argument("--grade", default="C", help="road grade letter (random roads)")
    sim.add_argument(
        "--grades",
        choices=list(GRADES),
        default="iso",
        help="grade convention: ISO 8608 classes A-H (default), or the thesis's B-E (one class "
        "rougher than ISO's letters: the thesis's C is 64e-6 m^3, ISO's C 256e-6 m^3)",
    )
    sim.add_argument("--g-q", type=float, help="road roughness G_q(n0), m^3 (overrides --grade)")
    sim.add_argument("--convention", choices=["psd", "thesis"], default="psd")
    sim.add_argument("--seed", type=int, default=0)
    sim.add_argument("--duration", type=float, default=5.0, help="s")
    sim.add_argument("--dt", type=float, default=1e-3, help="output step, s")
    sim.add_argument("--delay", type=float, help="constant actuator delay, s (0.02 is 20 ms)")
    sim.add_argument("--thesis-delay", action="store_true", help="d(t) = 1 + 4|sin t| ms")
    sim.add_argument("--gain", help="state-feedback gain K: 'k1,k2,...' (rows split by ';')")
    sim.add_argument("--u-max", type=float, help="actuator force limit, N")
    sim.add_argument("--stroke-limit", type=float, default=0.08, help="m")
    sim.add_argument("--progress", action="store_true")
    sim.set_defaults(func=cmd_simulate)

    mod = sub.add_parser("model", help="print a model's state-space matrices and modes")
    mod.add_argument("--model", choices=list(MODELS), default="quarter")
    mod.add_argument("--stroke-limit", type=float, default=0.08, help="m")
    mod.set_defaults(func=cmd_model)

    rep = sub.add_parser(
        "reproduce", help="design every controller, run every experiment, write the report"
    )
    rep.add_argument("--chapter", default="all", help="a chapter number or 'all'")
    rep.add_argument("--out", default="reproduction", help="report directory")
    rep.add_argument("--quick", action="store_true", help="shorter roads, fewer Monte Carlo runs")
    rep.add_argument("--seed", type=int, default=2026, help="seed of every random road and path")
    rep.add_argument(
        "--screenshot", action="store_true", help="render the report in headless chromium"
    )
    rep.add_argument(
        "--update-docs",
        metavar="MARKDOWN",
        help="replace the generated numbers section of this file (docs/reproduction.md)",
    )
    rep.set_defaults(func=cmd_reproduce)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(_joined(sys.argv[1:] if argv is None else list(argv)))
    try:
        return args.func(args)
    except SuspensionError as e:
        print(f"suspension: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
