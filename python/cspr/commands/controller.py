"""The controller options of ``cspr simulate`` and the controller they give."""

from __future__ import annotations

import argparse

import cspr

from .common import UsageError, add_options, choices, finite_float, option, positive_float

#: Controller options; the three modes are keywords of ``CascadePD``.
GAINS = (
    option("--kp", "kp", type=positive_float, help="proportional gain, N m/rad (with --kd)"),
    option("--kd", "kd", type=finite_float, help="derivative gain, N m s/rad (with --kp)"),
    option(
        "--crossover", "crossover", type=positive_float, metavar="W", help="w_c for eq (26), rad/s"
    ),
    option(
        "--phase-margin",
        "phase_margin_deg",
        type=finite_float,
        metavar="DEG",
        help="phi_m for eq (26), degrees",
    ),
)
MODES = (
    option("--feedforward", "feedforward", choices=choices("controller", "feedforward"), help="feedforward term"),
    option("--damping", "damping", choices=choices("controller", "damping"), help="damping mode"),
    option("--mass", "mass", choices=choices("controller", "mass"), help="controller's mass model"),
)


def add_controller_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group(
        f"controller (default: gains of eq (26) at {cspr.paper.CROSSOVER:g} rad/s, "
        f"{cspr.paper.PHASE_MARGIN_DEG:g} deg)"
    )
    add_options(g, GAINS + MODES)


def check_controller_options(args: argparse.Namespace) -> None:
    """Usage errors among the controller options."""
    if (args.kp is None) != (args.kd is None):
        raise UsageError("--kp and --kd go together")
    if args.kp is not None and (args.crossover is not None or args.phase_margin_deg is not None):
        raise UsageError("give either --kp/--kd or --crossover/--phase-margin, not both")
    pm = args.phase_margin_deg
    if pm is not None and not 0.0 < pm < 90.0:
        raise UsageError(f"--phase-margin must lie in (0, 90) degrees, got {pm}")


def controller(args: argparse.Namespace, robot, scenario):
    """The controller the options ask for, on top of the scenario's own
    controller options."""
    check_controller_options(args)
    modes = {o.keyword: getattr(args, o.keyword) for o in MODES}
    modes = {k: v for k, v in modes.items() if v is not None}
    base = dict(getattr(scenario, "controller", None) or {})
    if args.kp is not None:
        base.update(kp=args.kp, kd=args.kd)
    if args.crossover is not None or args.phase_margin_deg is not None:
        base.update(kp=None, kd=None)
        for k in ("crossover", "phase_margin_deg"):
            if getattr(args, k) is not None:
                base[k] = getattr(args, k)
    for o in MODES:
        if base.get(o.keyword) is not None:
            modes.setdefault(o.keyword, base[o.keyword])
    if base.get("kp") is not None:
        return cspr.CascadePD(base["kp"], base["kd"], **modes)
    tune = {k: base[k] for k in ("crossover", "phase_margin_deg") if base.get(k) is not None}
    return cspr.CascadePD.tuned(robot, **tune, **modes)
