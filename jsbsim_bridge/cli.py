"""The ``afcsim`` command line.

Every failure a user can cause (bad option, unknown aircraft, malformed XML, failed trim,
unwritable output) ends with one line ``afcsim: error: ...`` on stderr and exit status 2;
nothing already written is removed.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from jsbsim_bridge.errors import AfcsimError

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, without the usage block."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see --help)\n")


def _number(lo: float, hi: float, *, lo_open: bool = False) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
        if value < lo or value > hi or (lo_open and value == lo):
            left = "(" if lo_open else "["
            raise argparse.ArgumentTypeError(f"{value:g} is outside {left}{lo:g}, {hi:g}]")
        return value

    return parse


def _print_json(payload: dict[str, Any]) -> None:
    from jsbsim_bridge.recorder import _jsonable

    print(json.dumps(_jsonable(payload), indent=2))


def cmd_trim(args: argparse.Namespace) -> int:
    """Trim in level flight and report the trim and the measured static derivatives."""
    from jsbsim_bridge.flight import setup_trimmed
    from jsbsim_bridge.trim import measure_static_derivatives

    s = setup_trimmed(
        aircraft=args.aircraft,
        root=args.root,
        altitude_ft=args.altitude_ft,
        throttle=args.throttle,
        verbose=args.verbose,
    )
    d = measure_static_derivatives(s.fdm, s.bound, s.trim)
    t = s.trim
    payload = {
        "aircraft": s.fdm.get_model_name(),
        "jsbsim_root": str(Path(s.fdm.get_root_dir()).resolve()),
        "altitude_ft": t.altitude_ft,
        "throttle": t.throttle,
        "airspeed_kts": t.airspeed_kts,
        "alpha_deg": t.alpha_deg,
        "pitch_deg": t.pitch_deg,
        "elevator_cmd_norm": t.elevator_cmd_norm,
        "weight_lbf": s.bound.get("weight"),
        "wingspan_ft": s.bound.get("span"),
        "wing_area_ft2": s.bound.get("wing_area"),
        "qbar_psf": t.qbar_psf,
        "engine_rpm": t.engine_rpm,
        "Cm_alpha": d.Cm_alpha,
        "Cn_beta": d.Cn_beta,
        "Cl_beta": d.Cl_beta,
        "trim_method": "JSBSim longitudinal trim (tLongitudinal) inside a root search on "
        "airspeed for the requested throttle; roll balanced by the XML's "
        "fixed rigging",
        "lateral_residuals": {
            "pdot_rad_s2": t.pdot_rad_s2,
            "rdot_rad_s2": t.rdot_rad_s2,
            "vdot_ft_s2": t.vdot_ft_s2,
        },
    }
    if args.json:
        _print_json(payload)
    else:
        for key, value in payload.items():
            print(f"{key:>20}: {value}")
    return 0


def cmd_fly(args: argparse.Namespace) -> int:
    """Fly a maneuver headless and write history.csv and summary.json."""
    from jsbsim_bridge.flight import fly_level

    if args.maneuver != "level":
        raise AfcsimError(f"unknown maneuver {args.maneuver!r}; available: level")
    summary = fly_level(
        args.out,
        duration_s=args.duration,
        aircraft=args.aircraft,
        root=args.root,
        altitude_ft=args.altitude_ft,
        throttle=args.throttle,
        verbose=args.verbose,
    )
    print(
        f"{summary['status']}: {summary['duration_s']:.1f} s flown, "
        f"max altitude deviation {summary['max_altitude_deviation_ft']:.1f} ft, "
        f"max bank {summary['max_abs_bank_deg']:.2f} deg -> {args.out}"
    )
    return 0 if summary["status"] in ("completed", "ground") else 1


def build_parser() -> argparse.ArgumentParser:
    """The ``afcsim`` argument parser with all its subcommands."""
    parser = _Parser(prog="afcsim", description=__doc__.splitlines()[0])
    parser.add_argument("--verbose", action="store_true", help="let JSBSim print its output")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def aircraft_options(p: argparse.ArgumentParser) -> None:
        p.add_argument("--aircraft", default="afcuas", help="JSBSim model name")
        p.add_argument(
            "--root",
            type=Path,
            default=None,
            help="JSBSim root directory (default: the installed one)",
        )
        p.add_argument(
            "--altitude-ft",
            type=_number(500, 15000),
            default=3000.0,
            help="trim altitude, ft MSL (default 3000)",
        )
        p.add_argument(
            "--throttle",
            type=_number(0, 1, lo_open=True),
            default=0.75,
            help="trim throttle, 0-1 (default 0.75)",
        )
        p.add_argument("--verbose", action="store_true", help="let JSBSim print its output")

    p = sub.add_parser("trim", help="trim in level flight and measure static derivatives")
    aircraft_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_trim)

    p = sub.add_parser("fly", help="fly a maneuver headless, write history and summary")
    p.add_argument("maneuver", help="maneuver name: level")
    aircraft_options(p)
    p.add_argument(
        "--duration",
        type=_number(0, 3600, lo_open=True),
        default=120.0,
        help="seconds to fly (default 120)",
    )
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.set_defaults(func=cmd_fly)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``afcsim`` console command."""
    parser = build_parser()
    args = parser.parse_args(argv)
    args.verbose = bool(getattr(args, "verbose", False))
    try:
        return int(args.func(args))
    except AfcsimError as exc:
        print(f"afcsim: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("afcsim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
