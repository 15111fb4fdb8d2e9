"""The `footwell` command line.

    footwell model       print the loaded model and draw it in the vehicle interior
    footwell reproduce   the paper's braking optimisation, three crashes, table and figures

A user's mistake (a bad file, option or value) ends with a message and exit code 2, never a
traceback; a simulation that fails ends with exit code 3.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from footwell import __version__
from footwell.errors import FootwellError, FootwellInputError, Problem

EXIT_USAGE = 2
EXIT_FAILED_RUN = 3


def _parse_set(values: list[str] | None) -> dict:
    """--set NAME=VALUE pairs; VALUE is a number, true/false, a string or a JSON list."""
    out = {}
    problems = []
    for item in values or []:
        if "=" not in item:
            problems.append(Problem("option --set", f"{item!r} must be NAME=VALUE, e.g. muscles.vasti.fmax_N=8000"))
            continue
        name, raw = item.split("=", 1)
        raw = raw.strip()
        try:
            val = json.loads(raw)
        except json.JSONDecodeError:
            val = raw
        out[name.strip()] = val
    if problems:
        raise FootwellInputError(problems)
    return out


def _load(args):
    from footwell.model.model import load_model

    return load_model(param_dir=args.params, overrides=_parse_set(args.set))


def cmd_model(args) -> int:
    from footwell.io.figures import included_angles_deg, model_figure
    from footwell.io.output import check_writable
    from footwell.model.summary import model_summary
    from footwell.simulate import design_state

    model = _load(args)
    print(model_summary(model))
    if args.figure != "none":
        path = check_writable(args.figure, args.overwrite, "--figure")
        x = design_state(model)
        model_figure(model, x, path, title="footwell driver in the design posture (start of the static braking simulation)",
                     annotate=included_angles_deg(x))
        print(f"\nfigure: {path}")
    return 0


def cmd_reproduce(args) -> int:
    from footwell.experiments.reproduce import run_reproduction

    model = _load(args)
    return run_reproduction(model, args)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="footwell", description=__doc__.split("\n\n")[0])
    p.add_argument("--version", action="version", version=f"footwell {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(sp):
        sp.add_argument("--params", metavar="DIR", help="directory with your own copies of parameter files (default names)")
        sp.add_argument("--set", metavar="NAME=VALUE", action="append", help="override one parameter by name, e.g. muscles.vasti.fmax_N=8000")
        sp.add_argument("--overwrite", action="store_true", help="replace earlier outputs")

    m = sub.add_parser("model", help="print the loaded model and draw it")
    common(m)
    m.add_argument("--figure", default="footwell_model.png", metavar="PATH", help="PNG to draw the model to ('none' to skip)")
    m.set_defaults(func=cmd_model)

    r = sub.add_parser("reproduce", help="reproduce Hardin et al. 2004 (braking optimisation, three crashes)")
    common(r)
    r.add_argument("--out", default="footwell-reproduction", metavar="DIR", help="output directory")
    r.add_argument("--seed", type=int, default=2004, help="seed of the simulated-annealing route")
    r.add_argument("--route", choices=("fast", "annealing", "both"), default="fast", help="braking optimisation route")
    r.add_argument("--quick", action="store_true", help="coarser settings for a fast check (CI)")
    r.add_argument("--sweep", action="store_true", help="also run the activation sweep (peaks against activation level)")
    r.set_defaults(func=cmd_reproduce)
    return p


class _Parser(argparse.ArgumentParser):
    pass


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its message
        return int(exc.code or 0) if exc.code in (0, None) else EXIT_USAGE
    try:
        return int(args.func(args) or 0)
    except FootwellInputError as exc:
        print(f"footwell: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except FootwellError as exc:
        print(f"footwell: {exc}", file=sys.stderr)
        return EXIT_FAILED_RUN
    except KeyboardInterrupt:
        print("footwell: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
