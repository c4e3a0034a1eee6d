"""The rotor and model options the command line asks for, and their description.

:func:`load_rotor` reads TURBINE, :func:`analysis_options` turns the model options of
:func:`rotoropt.cli.args.add_model_options` into
:class:`~rotoropt.analysis.operating.AnalysisOptions`; :func:`describe_model` and
:func:`model_options_dict` say what was used (text and JSON).
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["analysis_options", "closure", "describe_model", "load_rotor", "model_options_dict",
           "polar_options", "stall_delay_name"]


def load_rotor(args):
    from rotoropt.formats.turbine import load_turbine

    return load_turbine(args.turbine, n_stations=getattr(args, "stations", None))


def closure(args):
    from rotoropt.bemt import Classical, NoLoss, Prandtl, WilsonWalker, Xu, model_preset

    preset = model_preset("ccblade" if args.ccblade_compatible else args.model).closure
    momentum = Classical() if args.momentum == "classical" else WilsonWalker()
    hub = not args.no_hub_loss
    if args.tip_loss == "prandtl":
        loss = Prandtl(tip=True, hub=hub)
    elif args.tip_loss == "xu":
        loss = Xu(tip=True, hub=hub)
    else:
        loss = Prandtl(tip=False, hub=True) if hub else NoLoss()
    drag = bool(args.drag_in_induction or preset.drag_in_induction)
    return dataclasses.replace(preset, momentum=momentum, loss=loss, drag_in_induction=drag,
                               integration=args.integration or preset.integration)


def analysis_options(args, rotor):
    """The model options of the command line.

    Polar options not given on the command line are left to the model, which
    takes the turbine file's own ``[polars]`` table if it has one.
    """
    from rotoropt.analysis.operating import AnalysisOptions
    from rotoropt.polars.options import PolarOptions

    changes = {k: v for k, v in (("extrapolation", args.extrapolation),
                                 ("aspect_ratio", args.aspect_ratio),
                                 ("smoothing", args.smoothing),
                                 ("stall_delay_form", args.stall_delay_form)) if v is not None}
    if args.stall_delay is not None:
        from rotoropt.sections import stall_delay_model

        changes["stall_delay"] = stall_delay_model(args.stall_delay)
    polars = None
    if changes:
        base = rotor.polar_options
        polars = dataclasses.replace(base if isinstance(base, PolarOptions) else PolarOptions(),
                                     **changes)
    return AnalysisOptions(closure=closure(args), yaw_deg=args.yaw, n_sectors=args.sectors,
                           tilt=not args.no_tilt, shear=not args.no_shear,
                           precurve=not args.no_precurve, polars=polars,
                           shear_exponent=args.shear, rho=args.rho, hub_height=args.hub_height)


def describe_model(args, model) -> str:
    loss = {"prandtl": "Prandtl", "xu": "Xu", "none": "no"}[args.tip_loss] + " tip loss"
    hub = "no hub loss" if args.no_hub_loss else "hub loss"
    mom = "Wilson-Walker" if args.momentum == "wilson-walker" else "classical"
    cl = model.options.closure
    po = polar_options(model)
    delay = stall_delay_name(po)
    return (f"preset '{'ccblade' if args.ccblade_compatible else args.model}', "
            f"{mom} momentum, {loss}, {hub}, drag in induction {'yes' if cl.drag_in_induction else 'no'}, "
            f"precone closure '{cl.precone_closure}', {cl.integration} rule, "
            f"stall delay {delay}{'' if delay == 'none' else ' (' + po.stall_delay_form + ')'}, "
            f"rho {model.rho:g} kg/m^3, hub height {model.hub_height:g} m, "
            f"swept area {model.area:.6g} m^2 (rotor-plane radius {model.rotor_radius:.4f} m, "
            f"precone and prebend), tilt {'on' if model.tilt else 'off'} "
            f"({np.degrees(model.tilt):g} deg), shear exponent {model.shear:g}, "
            f"precurve {'on' if model.options.precurve else 'off'}, yaw {model.options.yaw_deg:g} deg, "
            f"{model.n_sectors} azimuth sector{'s' if model.n_sectors > 1 else ''}, "
            f"polars: {polar_options(model).extrapolation} extrapolation")


def stall_delay_name(po) -> str:
    from rotoropt.sections import STALL_DELAYS, stall_delay_model

    for name in STALL_DELAYS:
        if stall_delay_model(name) == po.stall_delay:
            return name
    return type(po.stall_delay).__name__


def polar_options(model):
    """The polar options the model used (its own choice when the CLI gave none)."""
    from rotoropt.polars.options import PolarOptions

    return (getattr(model, "polar_options", None) or model.options.polars or PolarOptions())


def model_options_dict(args, model) -> dict:
    cl = model.options.closure
    return {
        "momentum": args.momentum,
        "tip_loss": args.tip_loss,
        "hub_loss": not args.no_hub_loss,
        "drag_in_induction": bool(cl.drag_in_induction),
        "precone_closure": cl.precone_closure,
        "preset": "ccblade" if args.ccblade_compatible else args.model,
        "integration": cl.integration,
        "stall_delay": stall_delay_name(polar_options(model)),
        "stall_delay_form": polar_options(model).stall_delay_form,
        "rho": float(model.rho),
        "hub_height": float(model.hub_height),
        "swept_area_m2": float(model.area),
        "rotor_radius_m": float(model.rotor_radius),
        "yaw_deg": float(model.options.yaw_deg),
        "tilt_deg": float(np.degrees(model.tilt)),
        "shear_exponent": float(model.shear),
        "precurve": bool(model.options.precurve),
        "n_sectors": int(model.n_sectors),
        "extrapolation": polar_options(model).extrapolation,
    }
