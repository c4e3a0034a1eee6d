"""Operating-point analysis: the BEMT equations solved by CasADi, checked by the float solver.

:class:`BEMTModel` is built once per rotor and set of options. It holds the station data
(geometry, solidity, cone, fitted polars); the compiled per-station kernel
(:mod:`rotoropt.analysis.kernel`: R(φ), dR/dφ and every station quantity, mapped over
stations, sectors and points); a CasADi residual R(φ; V, Ω, θ, chord, twist) of every
station and sector written with the same functions of :mod:`rotoropt.bemt`, its Newton
``rootfinder``; and CasADi functions of the rotor totals whose derivatives come from the
implicit-function theorem through the rootfinder.

:meth:`BEMTModel.solve` runs a damped Newton on all stations and sectors at once (the
kernel; the rootfinder where the kernel does not apply) from the previous solution or the
a = 1/3 guess, then verifies every station against the float residual and proves the
physical branch — no sign change of R between the root and π/2 on the bracketing solver's
own scan grid (:func:`rotoropt.analysis.reference.largest_root_check`, independent of
CasADi). A station on a wrong root, or not converged, is re-solved by bracketing, Newton
polishing; a station with no windmill root is reported with its region. Nothing is
silently zeroed and no NaN reaches the result.

:meth:`BEMTModel.solve_many` (and :func:`surface`) solve whole grids: one Newton on every
(point, sector, station) φ of a chunk at once, the same proof, and the points that fail it
solved by :meth:`BEMTModel.solve` with bracketing.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from rotoropt.analysis import kernel, reference
from rotoropt.analysis.floatpolar import NumpyPolar, PiecewiseCubic, TablePolar
from rotoropt.analysis.floatstate import RootValues
from rotoropt.analysis.limits import check_operating_point
from rotoropt.analysis.results import BatchResult, OperatingPointResult, StationResults
from rotoropt.analysis.spanwise import SpanwiseRecord
from rotoropt.analysis.stations import Stations
from rotoropt.analysis.symbols import ModelSymbols, SymbolicStations
from rotoropt.bemt import (
    Closure,
    InflowGeometry,
    StationContext,
    curvature,
    distributed_loads,
    flap_moment_matrix,
    inflow_geometry,
    integration_weights,
    rotor_coefficients,
    rotor_totals,
    solidity,
    station_state,
    wind_components,
)
from rotoropt.errors import InputError
from rotoropt.polars.options import PolarOptions
from rotoropt.rotor import Rotor
from rotoropt.sections import station_polars
from rotoropt.symbolic import Expr

RPM = 2.0 * np.pi / 60.0
#: Output names of the rotor totals, in the order of :attr:`BEMTModel.totals_function`.
TOTALS = ("thrust", "torque", "power", "root_flap_moment")
#: Unknowns (φ of every point, sector and station) solved together by a batch chunk.
_BATCH_UNKNOWNS = 16384


@dataclass(frozen=True)
class AnalysisOptions:
    """Model and solver choices for an analysis.

    closure
        Momentum model, loss model, drag in the induction, precone closure.
    yaw_deg
        Yaw misalignment γ (deg).
    n_sectors
        Azimuth sectors for averaging; ``None`` means 1 for an axisymmetric
        inflow and 4 (CCBlade's default) when yaw, tilt or shear are present.
    tilt, shear, precurve
        Include the rotor's shaft tilt, the environment's wind shear, the
        blade's precurve/presweep (all default True; switch off to compare with
        codes that omit them).
    shear_exponent, rho, hub_height
        Override the environment's values (hub height: the rotor's).
    polars
        :class:`~rotoropt.sections.PolarOptions`; ``None`` takes the turbine file's
        ``[polars]`` table if it has one, else the defaults.
    verify
        Re-check every station with the float residual (default True).
    """

    closure: Closure = field(default_factory=Closure)
    yaw_deg: float = 0.0
    n_sectors: int | None = None
    tilt: bool = True
    shear: bool = True
    precurve: bool = True
    shear_exponent: float | None = None
    rho: float | None = None
    polars: PolarOptions | None = None
    verify: bool = True
    hub_height: float | None = None
    residual_tol: float = 1e-10


class BEMTModel:
    """A rotor ready to be analysed: build once, solve many operating points."""

    def __init__(self, rotor: Rotor, options: AnalysisOptions | None = None) -> None:
        self.rotor = rotor
        self.options = options = options or AnalysisOptions()
        b = rotor.blade
        env = rotor.environment
        self.rho = options.rho if options.rho is not None else env.rho
        self.shear = (options.shear_exponent if options.shear_exponent is not None
                      else env.shear_exponent) if options.shear else 0.0
        self.hub_height = (options.hub_height if options.hub_height is not None
                           else rotor.hub_height)
        self.tilt = rotor.tilt if options.tilt else 0.0
        self.yaw = np.radians(options.yaw_deg)
        axisym = self.shear == 0.0 and self.tilt == 0.0 and self.yaw == 0.0
        n_sec = options.n_sectors or (1 if axisym else 4)
        self.n_sectors = int(n_sec)
        polar_options = options.polars or rotor.polar_options or PolarOptions()
        self.polar_options = polar_options
        self.polars = station_polars(rotor, polar_options)

        # Integration nodes: hub, stations, tip, with zero load at both ends (as CCBlade/AeroDyn).
        tol = 1e-9 * rotor.tip_radius
        s = b.span
        self.interior = (s > rotor.hub_radius + tol) & (s < rotor.tip_radius - tol)
        if not self.interior.any():
            raise InputError("no blade station lies strictly between hub and tip",
                             source=rotor.source, field="span")
        pc = b.precurve if options.precurve else np.zeros_like(s)
        sw = b.presweep if options.precurve else np.zeros_like(s)
        nodes = s[self.interior]
        full = np.concatenate([[rotor.hub_radius], nodes, [rotor.tip_radius]])
        pc_full = np.interp(full, s, pc)
        sw_full = np.interp(full, s, sw)
        x_az, y_az, z_az, cone, arc = curvature(full, pc_full, sw_full, rotor.precone)
        self.full_span = full
        self.arc = arc
        self.z_az_full = z_az
        w = integration_weights(arc, options.closure.integration)
        ii = slice(1, -1)
        self._geo = dict(x_az=x_az[ii], y_az=y_az[ii], z_az=z_az[ii], cone=cone[ii])
        # one swept area for every coefficient and table: the rotor's (precone and prebend)
        self.rotor_radius = rotor.rotor_radius
        self.area = rotor.swept_area
        idx = np.flatnonzero(self.interior)
        n_int = idx.size
        self.n_interior = n_int
        # Flattened (sector, station) points
        self.azimuths = 2 * np.pi * np.arange(self.n_sectors) / self.n_sectors
        self.point_station = np.tile(idx, self.n_sectors)
        self.point_sector = np.repeat(np.arange(self.n_sectors), n_int)
        ps = self.point_station
        cone_int = np.tile(cone[ii], self.n_sectors)
        self.stations = Stations(
            B=rotor.n_blades, R=rotor.tip_radius, R_hub=rotor.hub_radius, s=s[ps],
            chord=b.chord[ps].copy(), twist=np.radians(b.twist_deg)[ps],
            elastic_twist=np.radians(b.elastic_twist_deg)[ps],
            sigma=solidity(rotor.n_blades, b.chord[ps], s[ps]), cone=cone_int,
            alpha_stall=self.polars.alpha_stall[ps],
            # t/c for the cascade correction's thickness term (the only equation using it)
            thickness=self._cascade_thickness(rotor, options)[ps],
        )
        # Constant integration weights over the flattened points (per blade, sector mean).
        w_int = w[ii]
        self._wT = np.tile(w_int * np.cos(cone[ii]), self.n_sectors) / self.n_sectors
        self._wQ = np.tile(w_int * z_az[ii], self.n_sectors) / self.n_sectors
        flap = flap_moment_matrix(arc)  # rows: full nodes; columns: full nodes
        self._flap = np.ascontiguousarray(flap[:, ii])  # contiguous: no copy per product
        # the root row of the flap-moment quadrature over the flattened points (sector mean)
        self._flap_row = np.tile(self._flap[0], self.n_sectors) / self.n_sectors
        self._pieces = PiecewiseCubic(self.polars)
        self._tiles: dict[int, InflowGeometry] = {}
        self._np_polar = NumpyPolar(self.polars, ps, self._pieces)

    # ------------------------------------------------------------- kinematics
    @staticmethod
    def _cascade_thickness(rotor: Rotor, options: AnalysisOptions) -> np.ndarray:
        """t/c per station for the cascade correction: the blade's, else its airfoils'
        (:meth:`Rotor.station_thickness`); with the correction on and no t/c anywhere, an
        error rather than a silent t/c = 0."""
        tc = rotor.station_thickness()
        if tc is not None:
            return tc
        if options.closure.cascade:
            raise InputError("the cascade correction needs the relative thickness t/c of every "
                             "station: give the blade's relative_thickness or each airfoil's",
                             source=rotor.source, field="relative_thickness")
        return np.zeros(rotor.blade.n_stations)

    def _vxvy(self, V, omega, points: int = 1):
        """(Vx, Vy) of every (sector, station); of ``points`` points given V and Ω per
        (point, sector, station) when ``points`` > 1."""
        g = self._geo
        if not isinstance(V, (ca.MX, ca.SX)):
            # one call: the same element-wise operations on repeated stations (the azimuths
            # and geometry repeated once per number of points; their inflow geometry kept)
            geo = self._tiles.get(points)
            if geo is None:
                if len(self._tiles) > 8:
                    self._tiles.clear()
                t = {k: np.tile(v, self.n_sectors * points) for k, v in g.items()}
                psi = np.tile(np.repeat(self.azimuths, self.n_interior), points)
                geo = self._tiles[points] = inflow_geometry(
                    psi, **t, tilt=self.tilt, yaw=self.yaw, hub_height=self.hub_height,
                    shear=self.shear)
                for v in vars(geo).values():
                    if isinstance(v, np.ndarray):
                        v.setflags(write=False)
            return wind_components(V, omega, 0.0, x_az=None, y_az=None, z_az=None, cone=None,
                                   geometry=geo)
        vx, vy = zip(*(wind_components(V, omega, psi, **g, tilt=self.tilt, yaw=self.yaw,
                                       hub_height=self.hub_height, shear=self.shear)
                       for psi in self.azimuths))
        return ca.vertcat(*vx), ca.vertcat(*vy)

    def numeric_context(self, V: float, omega: float, pitch: float,
                        st: Stations | None = None) -> StationContext:
        """The float solvers' input at one operating point (m/s, rad/s, rad); ``st``
        replaces the model's station data (a designed blade)."""
        vx, vy = self._vxvy(V, omega)
        return StationContext(st=st or self.stations, polar=self._np_polar,
                              closure=self.options.closure, pitch=pitch, vx=vx, vy=vy)

    # ----------------------------------------------------------------- CasADi
    @cached_property
    def _symbols(self) -> ModelSymbols:
        return self._build_symbols(None)

    def _build_symbols(self, table: ca.MX | None) -> ModelSymbols:
        """The symbols and station state; the polar the splines' nodes, or (``table``)
        the :class:`TablePolar` reading :attr:`polar_table` from that input."""
        n = self.n_interior
        m = n * self.n_sectors
        phi = ca.MX.sym("phi", m)
        V = ca.MX.sym("V")
        omega = ca.MX.sym("omega")
        pitch = ca.MX.sym("pitch")
        chord = ca.MX.sym("chord", n)
        twist = ca.MX.sym("twist", n)
        p = ca.vertcat(V, omega, pitch, chord, twist)
        rep = [chord] * self.n_sectors
        chord_pts = ca.vertcat(*rep)
        twist_pts = ca.vertcat(*([twist] * self.n_sectors))
        st = self.stations
        st_sym = SymbolicStations(st, chord_pts, twist_pts)
        vx, vy = self._vxvy(V, omega)
        polar = (self.polars.subset(self.point_station).casadi_polar() if table is None
                 else TablePolar(self._pieces, self.point_station, table, self.polars))
        state = station_state(phi, st=st_sym, polar=polar, closure=self.options.closure,
                              pitch=pitch, vx=vx, vy=vy)
        return ModelSymbols(phi=phi, p=p, state=state, chord_pts=chord_pts, twist=twist,
                        pitch=pitch, omega=omega)

    @cached_property
    def residual_function(self) -> ca.Function:
        s = self._symbols
        return ca.Function("bemt_residual", [s.phi, s.p], [s.state.residual],
                           ["phi", "p"], ["R"])

    @cached_property
    def outputs_function(self) -> ca.Function:
        """(φ, p) → every station quantity the result reports, in one call."""
        s = self._symbols
        st = s.state
        names = ["residual", "a", "ap", "F", "k", "alpha", "cl", "cd", "W"]
        return ca.Function("bemt_outputs", [s.phi, s.p], [getattr(st, n) for n in names],
                           ["phi", "p"], names)

    @cached_property
    def rootfinder(self) -> ca.Function:
        # Newton converges in 4–8 steps from a fair start; a solve that has not by 20 is
        # bracketed instead (fast failure matters in batches)
        opts = {"abstol": 1e-13, "abstolStep": 1e-15, "max_iter": 20, "error_on_fail": False,
                "print_iteration": False, "show_eval_warnings": False}
        return ca.rootfinder("bemt_newton", "newton", self.residual_function, opts)

    def _totals_expr(self, s: ModelSymbols):
        """Thrust, torque, power and root flap moment as CasADi expressions of φ and p."""
        st = s.state
        Np, Tp = distributed_loads(self.rho, st.W, s.chord_pts, st.cl, st.cd, s.phi)
        b = self.rotor.blade
        # ξ = φ − α = β₀ + β_e + θ at the root node (A.81); the hub node takes the first
        # station's twist, a design variable when that station is interior
        root_twist = s.twist[0] if self.interior[0] else np.radians(b.twist_deg[0])
        xi = root_twist + np.radians(b.elastic_twist_deg[0]) + s.pitch
        return rotor_totals(Np, Tp, n_blades=self.rotor.n_blades, w_thrust=self._wT,
                            w_torque=self._wQ, w_flap=self._flap_row, xi=xi, omega=s.omega)

    @cached_property
    def totals_function(self) -> ca.Function:
        """(φ, p) → (thrust, torque, power, root flap moment)."""
        s = self._symbols
        T, Q, P, Mf = self._totals_expr(s)
        return ca.Function("bemt_totals", [s.phi, s.p], [T, Q, P, Mf],
                           ["phi", "p"], list(TOTALS))

    @cached_property
    def point_function(self) -> ca.Function:
        """(φ, p, polar) → residual, totals and the station quantities design constraints need.

        The building block of the SAND problem (:mod:`rotoropt.nlp.spec`): the same
        equations as the analysis, with φ a variable of the optimiser, and the polars
        read from the input ``polar`` = :attr:`polar_table` (:class:`TablePolar`).
        """
        table = ca.MX.sym("polar", self.polar_table.size)
        s = self._build_symbols(table)
        st = s.state
        T, Q, P, Mf = self._totals_expr(s)
        names = ["residual", "thrust", "torque", "power", "root_flap_moment", "alpha", "a", "cl"]
        outs = [st.residual, T, Q, P, Mf, st.alpha, st.a, st.cl]
        # the table is data: no derivative with respect to it is ever needed, and without
        # this every derivative function would carry a table-sized adjoint
        return ca.Function("bemt_point", [s.phi, s.p, table], outs, ["phi", "p", "polar"], names,
                           {"is_diff_in": [True, True, False]})

    @cached_property
    def polar_table(self) -> np.ndarray:
        """The station polars' cubic pieces, flat: the ``polar`` input of :attr:`point_function`."""
        return self._pieces.flat_table()

    @cached_property
    def sensitivity_function(self) -> ca.Function:
        """(φ guess, p) → totals and their Jacobians d(T, Q, P, M)/dp through the solve."""
        p = ca.MX.sym("p", self._symbols.p.shape[0])
        g = ca.MX.sym("phi0", self._symbols.phi.shape[0])
        phi = self.rootfinder(g, p)
        tot = self.totals_function.call({"phi": phi, "p": p})
        out = ca.vertcat(*(tot[k] for k in TOTALS))
        return ca.Function("bemt_sensitivity", [g, p], [out, ca.jacobian(out, p)],
                           ["phi0", "p"], ["totals", "jacobian"])

    def parameters(self, V: float, omega: float, pitch: float, chord: np.ndarray | None = None,
                   twist: np.ndarray | None = None) -> np.ndarray:
        """The parameter vector p = (V, Ω, θ, chord, twist) of the CasADi functions (SI, rad);
        chord and twist at the interior stations default to the rotor's."""
        b = self.rotor.blade
        idx = np.flatnonzero(self.interior)
        c = b.chord[idx] if chord is None else np.asarray(chord, float)
        t = np.radians(b.twist_deg[idx]) if twist is None else np.asarray(twist, float)
        return np.concatenate([[V, omega, pitch], c, t])

    # ------------------------------------------------------------------ solve
    def cold_guess(self, V: float, omega: float) -> np.ndarray:
        """φ with a = 1/3, a' = 0: the optimum-rotor induction, a good windmill start."""
        vx, vy = self._vxvy(V, omega)
        return np.arctan2(vx * (2.0 / 3.0), vy)

    def solve(self, wind: float, rotor_speed_rpm: float, pitch_deg: float, *,
              warm_start: np.ndarray | None = None, bracket: bool = False) -> OperatingPointResult:
        """Solve one operating point (wind m/s, rotor speed rpm, pitch deg).

        ``warm_start`` is the ``phi_points`` of a neighbouring result; ``bracket=True``
        skips the first Newton attempt and brackets every station (then polishes).

        The IEA-15 at 8 m/s and 6 rpm: every station on the windmill branch, C_P and
        power, and the angle of attack at one station (``stations`` is a record of arrays):

        >>> import numpy as np
        >>> import rotoropt as ro
        >>> model = ro.BEMTModel(ro.load_turbine("IEA-15-240-RWT"))
        >>> r = model.solve(8.0, 6.0, 0.0)
        >>> r.converged, r.windmill, round(r.cp, 3), round(r.power / 1e6, 2)
        (True, True, 0.462, 6.6)
        >>> round(float(np.degrees(r.stations.alpha[10])), 2)
        8.59
        """
        check_operating_point(wind, rotor_speed_rpm, pitch_deg)
        t0 = time.perf_counter()
        V = float(wind)
        omega = float(rotor_speed_rpm) * RPM
        pitch = np.radians(float(pitch_deg))
        ctx = self.numeric_context(V, omega, pitch)
        # the CasADi functions' parameters: not needed on the compiled kernel's path
        p = (None if self._evaluator is not None and not bracket and omega != 0.0
             else self.parameters(V, omega, pitch))
        fell_back = False
        if omega == 0.0:
            # parked: a' = ∞·0 is undefined; the rotor induces nothing, the blade sees V
            phi = np.arctan2(ctx.vx, ctx.vy)
            region = np.full(phi.size, reference.PARKED, dtype=object)
            return self._result(V, omega, pitch, phi, region, ctx, time.perf_counter() - t0, False,
                                p)
        if bracket:
            phi, region, fell_back = self._bracket_and_polish(ctx, p)
        else:
            # the cold guess of cold_guess, from the inflow already in ctx
            guess = (np.arctan2(ctx.vx * (2.0 / 3.0), ctx.vy) if warm_start is None
                     else np.asarray(warm_start, float))
            if self._evaluator is not None:
                # the compiled kernel: damped Newton, and every station quantity at the root
                phi, out = kernel.newton(self._evaluator, guess, pitch, ctx.vx, ctx.vy)
                outs = dict(zip(kernel.OUTPUTS, out))
            else:
                phi = np.array(self.rootfinder(guess, p)).ravel()
                # one CasADi call gives the acceptance check its residual and a, and the
                # result every station quantity
                outs = self._station_outputs(phi, p)
            if self._accept(phi, ctx, p, outs):  # every station windmill: region None
                return self._result(V, omega, pitch, phi, None, ctx,
                                    time.perf_counter() - t0, False, p, outs)
            if p is None:
                p = self.parameters(V, omega, pitch)
            phi, region, fell_back = self._bracket_and_polish(ctx, p)
        return self._result(V, omega, pitch, phi, region, ctx, time.perf_counter() - t0,
                            fell_back, p)

    @cached_property
    def check_function(self) -> ca.Function:
        """(φ, p) → residual and a at φ (CasADi's side of the acceptance check)."""
        s = self._symbols
        return ca.Function("bemt_check", [s.phi, s.p], [s.state.residual, s.state.a],
                           ["phi", "p"], ["residual", "a"])

    _OUTPUTS = ("residual", "a", "ap", "F", "k", "alpha", "cl", "cd", "W")

    @cached_property
    def _outputs_stacked(self) -> ca.Function:
        # the outputs of outputs_function stacked in one column: one array to convert
        s = self._symbols
        st = s.state
        return ca.Function("bemt_outputs_stacked", [s.phi, s.p],
                           [ca.vertcat(*(getattr(st, n) for n in self._OUTPUTS))])

    def _station_outputs(self, phi, p) -> dict[str, np.ndarray]:
        """outputs_function at (φ, p) as numpy arrays, by its output names."""
        flat = np.asarray(self._outputs_stacked(phi, p), float).reshape(len(self._OUTPUTS), -1)
        return dict(zip(self._OUTPUTS, flat))

    def _accept(self, phi, ctx, p, outs) -> bool:
        """Newton's roots are on the physical branch: finite, tiny residual, windmill, largest φ.

        CasADi's residual and a (from ``outs``, the station outputs at φ), then
        the float proof of :func:`rotoropt.analysis.reference.largest_root_check`
        (independent of CasADi; :func:`~rotoropt.analysis.reference.all_largest_roots`).
        """
        # (the range of φ is the proof's first test)
        res, a = outs["residual"], outs["a"]
        if res.size and not (np.abs(res).max() < self.options.residual_tol
                             and a.max() < 1.0):  # NaN fails both
            return False
        prefix = self._grid_prefix(ctx.pitch) if ctx.st is self.stations else None
        return reference.all_largest_roots(ctx, phi, tol=self._float_tol, prefix=prefix,
                                           values=self._root_values)

    @cached_property
    def _root_values(self) -> RootValues | None:  # the proof's R and a, stations taken twice
        return RootValues.build(self._np_ctx, copies=2)

    @cached_property
    def _evaluator(self) -> kernel.StationEvaluator | None:
        """The compiled station kernel on this blade (None where it does not apply)."""
        if not kernel.supported(self.options.closure, self.polars):
            return None
        k = kernel.kernel_for(self.options.closure, R_hub=self.rotor.hub_radius)
        n = self.n_interior
        return k.evaluator(self.stations.subset(slice(0, n)), self._np_polar.subset(slice(0, n)))

    def _grid_prefix(self, pitch, tiled: bool = True):
        """The largest-root proof's inflow-free grid residuals at this pitch
        (:class:`rotoropt.analysis.reference.PrefixCache`), one row per (sector, station),
        or per interior station if not ``tiled``; None where they depend on the inflow."""
        if not self._np_ctx.shares_prefix or np.ndim(pitch):
            return None
        if "_prefixes" not in self.__dict__:
            n = self.n_interior
            self._prefixes = reference.PrefixCache(
                lambda th: self.numeric_context(1.0, 1.0, th).subset(np.arange(n)))
        pitch = float(pitch)
        A, C = self._prefixes(pitch)
        if self.n_sectors == 1 or not tiled:
            return A, C
        last = self.__dict__.get("_tiled_prefix")  # the last pitch's, kept
        if last is None or last[0] != pitch or last[1] is not A:
            rows = np.tile(np.arange(self.n_interior), self.n_sectors)
            last = self._tiled_prefix = (pitch, A, A[rows], C[rows])
        return last[2], last[3]

    @cached_property
    def _np_ctx(self) -> StationContext:
        return self.numeric_context(1.0, 1.0, 0.0)

    @property
    def _float_tol(self) -> float:
        # verify=False: the float proof checks the branch only, not the residual's size
        return 10 * self.options.residual_tol if self.options.verify else np.inf

    def _bracket_and_polish(self, ctx, p):
        """Float bracketing for every station, then Newton (CasADi) from the bracketed roots."""
        ref = reference.solve_phi(ctx)
        phi = np.array(self.rootfinder(ref.phi, p)).ravel()
        wind = ref.region == reference.WINDMILL
        good = np.isfinite(phi) & (np.abs(phi - ref.phi) < 1e-8)
        polished = wind & good
        # non-windmill stations keep the bracketed root of their own residual
        out = np.where(polished, phi, ref.phi)
        return out, ref.region, bool(np.any(wind & ~good))

    # ---------------------------------------------------------------- batches
    def solve_many(self, wind: np.ndarray, rpm: np.ndarray, pitch_deg: np.ndarray, *,
                   chunk: int = 1024, progress: Callable[[int, int], None] | None = None,
                   initial: ArrayLike | None = None) -> BatchResult:
        """Many operating points: a vectorised float Newton per chunk, every point verified.

        All unknowns of a chunk — every (point, sector, station) φ — are solved at
        once by :func:`rotoropt.analysis.reference.newton_phi` (:func:`~rotoropt.analysis.
        reference.batch_roots`: from the proof's own grid scan, else the a = 1/3 guess), then
        the rejected points again from their nearest accepted neighbour. A point is
        accepted when every root has a float residual below ``residual_tol`` and
        passes :func:`rotoropt.analysis.reference.largest_root_check` (the largest-φ windmill
        root on the bracketing solver's grid); every other point is re-solved by
        :meth:`solve`, which brackets. The result has no per-station detail: use
        :meth:`solve` for that. ``initial`` (optional, points × unknowns: a result's
        ``phi_points`` or an NLP's φ) starts Newton instead; it proves nothing by itself.
        """
        wind = np.asarray(wind, float).ravel()
        rpm = np.asarray(rpm, float).ravel()
        pitch_deg = np.asarray(pitch_deg, float).ravel()
        if not (wind.size == rpm.size == pitch_deg.size):
            raise InputError("wind, rpm and pitch need one value per point", field="points")
        for v, r, p in zip(wind, rpm, pitch_deg):
            check_operating_point(float(v), float(r), float(p))
        n = wind.size
        T, Q, P, M = (np.zeros(n) for _ in range(4))
        conv = np.zeros(n, bool)
        wm = np.zeros(n, bool)
        rechecked = 0
        m = self.stations.s.size
        phis = np.zeros((m, n))
        if initial is not None and np.shape(initial) != (n, m):
            raise InputError(f"initial phi needs shape ({n}, {m})", field="initial")
        # the largest-root proof evaluates up to 48 angles per unknown: bound the unknowns
        # (four times more where points of one pitch share that work, see _batch_float)
        shared = self.numeric_context(1.0, 1.0, 0.0).shares_prefix
        chunk = max(1, min(int(chunk), (4 if shared else 1) * _BATCH_UNKNOWNS // m))
        for start in range(0, n, chunk):
            idx = np.arange(start, min(n, start + chunk))
            first = None if initial is None else np.asarray(initial, float)[idx].T
            ok, phi, tot = self._batch_float(idx, first, wind, rpm, pitch_deg)
            phis[:, idx] = phi
            T[idx], Q[idx], P[idx], M[idx] = tot
            conv[idx] = wm[idx] = ok
            if progress is not None:
                progress(int(idx[-1]) + 1, n)
        # second pass: start the rejected points from their nearest accepted neighbour
        bad = np.flatnonzero(~conv & (rpm > 0))
        good = np.flatnonzero(conv)
        if bad.size and good.size:
            near = good[np.argmin(np.abs(bad[:, None] - good[None, :]), axis=1)]
            for start in range(0, bad.size, chunk):
                sel = slice(start, start + chunk)
                ok, phi, tot = self._batch_float(bad[sel], phis[:, near[sel]], wind, rpm,
                                                 pitch_deg)
                T[bad[sel]], Q[bad[sel]], P[bad[sel]], M[bad[sel]] = tot
                conv[bad[sel]] = wm[bad[sel]] = ok
        # last resort, one by one with bracketing (this also reports the branch of each station)
        for i in np.flatnonzero(~conv):
            r = self.solve(wind[i], rpm[i], pitch_deg[i], bracket=rpm[i] > 0)
            T[i], Q[i], P[i], M[i] = r.thrust, r.torque, r.power, r.root_flap_moment
            conv[i], wm[i] = r.converged, r.windmill
            rechecked += 1
        cp, ct, cq = self.coefficients(P, T, Q, wind)
        return BatchResult(wind=wind, rpm=rpm, pitch_deg=pitch_deg, power=P, thrust=T, torque=Q,
                           root_flap_moment=M, cp=cp, ct=ct, cq=cq, converged=conv, windmill=wm,
                           rechecked=rechecked)

    def coefficients(self, power: Expr, thrust: Expr, torque: Expr,
                     wind: Expr) -> tuple[Expr, Expr, Expr]:
        """(C_P, C_T, C_Q) of totals at ``wind`` with this model's ρ, swept area and radius
        (:func:`rotoropt.bemt.rotor_coefficients`)."""
        return rotor_coefficients(power, thrust, torque, rho=self.rho, wind=wind,
                                  area=self.area, radius=self.rotor_radius)

    def _batch_context(self, wind, omega, pitch):
        """The float solvers' input (a StationContext) for the points (wind, ω, pitch), flattened
        point by point."""
        k = np.size(wind)
        m = self.stations.s.size
        vx, vy = self._vxvy(np.repeat(wind, m), np.repeat(omega, m), k)
        ps = np.tile(np.arange(m), k)
        return StationContext(st=self.stations.subset(ps),
                              polar=NumpyPolar(self.polars, self.point_station[ps], self._pieces),
                              closure=self.options.closure, pitch=np.repeat(pitch, m),
                              vx=vx, vy=vy)

    def _batch_float(self, idx, guess, wind, rpm, pitch_deg):
        """Float Newton from ``guess`` for the points ``idx``: (accepted, φ, totals).

        Newton, acceptance and totals all in numpy, on every unknown of the chunk at once.
        """
        m = self.stations.s.size
        k = idx.size
        om = rpm[idx] * RPM
        th = np.radians(pitch_deg[idx])
        ctx = self._batch_context(wind[idx], om, th)
        # stations of equal index and pitch differ only in their inflow: their grid residuals
        # share all but λ_r (None where they do not)
        flat, ok = reference.batch_roots(
            ctx, None if guess is None else np.asarray(guess, float).T.ravel(), m,
            prefix=self._batch_prefix(th, np.arange(k * m), m),
            residual_tol=self.options.residual_tol, tol=self._float_tol)
        ok &= om > 0
        phi = flat.reshape(k, m).T
        return ok, phi, self._float_totals(flat, ctx, om, th)

    def _batch_prefix(self, pitch, sel, m):
        """:meth:`_grid_prefix` of the unknowns ``sel`` of points at ``pitch``: stations of
        equal index and pitch differ only in their inflow, so they share it."""
        if not self._np_ctx.shares_prefix:
            return None
        u, pid = np.unique(pitch, return_inverse=True)
        A, C = (np.concatenate(x) for x in
                zip(*(self._grid_prefix(float(v), tiled=False) for v in u)))
        point, station = np.divmod(sel, m)
        return A, C, pid.ravel()[point] * self.n_interior + station % self.n_interior

    def _float_totals(self, flat, ctx, omega, pitch):
        """(T, Q, P, M_flap) per point from the flattened roots, in numpy (as _totals_expr)."""
        m = self.stations.s.size
        k = omega.size
        with np.errstate(all="ignore"):
            st = ctx.state(flat)
            Np, Tp = distributed_loads(self.rho, st.W, ctx.st.chord, st.cl, st.cd, flat)
            b = self.rotor.blade
            xi = np.radians(b.twist_deg[0]) + np.radians(b.elastic_twist_deg[0]) + pitch
            out = np.stack(rotor_totals(Np.reshape(k, m), Tp.reshape(k, m),
                                        n_blades=self.rotor.n_blades, w_thrust=self._wT,
                                        w_torque=self._wQ, w_flap=self._flap_row,
                                        xi=xi[:, None], omega=omega))
        return np.where(np.isfinite(out), out, 0.0)

    # -------------------------------------------------------------- results
    @cached_property
    def _xi_full_unpitched(self) -> np.ndarray:
        b = self.rotor.blade
        return np.radians(np.interp(self.full_span, b.span, b.twist_deg + b.elastic_twist_deg))

    @cached_property
    def _spanwise(self) -> SpanwiseRecord:
        b = self.rotor.blade
        return SpanwiseRecord(
            span=b.span, interior=self.interior, full_span=self.full_span,
            twist=np.radians(b.twist_deg + b.elastic_twist_deg), pieces=self._pieces,
            flap=self._flap, cone=self._geo["cone"], z_az=self._geo["z_az"],
            n_sectors=self.n_sectors, n_blades=self.rotor.n_blades)

    def _result(self, V, omega, pitch, phi, region, ctx, elapsed, fell_back, p, outs=None):
        # the station quantities by outputs_function's names (``outs``: already evaluated)
        st = dict(self._station_outputs(phi, p) if outs is None else outs)
        # region None: every station on the windmill branch (no per-station comparisons)
        windmill = region is None or bool((region == reference.WINDMILL).all())
        converged, parked_all = True, False
        if not windmill:
            brake, parked, no_root = (region == r for r in (reference.BRAKE, reference.PARKED,
                                                             reference.NO_ROOT))
            converged, parked_all = not no_root.any(), bool(parked.all())
            if brake.any():
                # in the propeller-brake state CCBlade's induction is a = k/(k − 1)
                st["a"] = np.where(brake, st["k"] / (st["k"] - 1.0), st["a"])
                st["W"] = np.sqrt((ctx.vx * (1 - st["a"])) ** 2
                                  + (ctx.vy * (1 + st["ap"])) ** 2)
            if parked.any():
                st["a"] = np.where(parked, 0.0, st["a"])
                st["ap"] = np.where(parked, 0.0, st["ap"])
                st["F"] = np.where(parked, 1.0, st["F"])
                st["W"] = np.where(parked, np.hypot(ctx.vx, ctx.vy), st["W"])
        Np, Tp = distributed_loads(self.rho, st["W"], self.stations.chord, st["cl"], st["cd"], phi)
        B = self.rotor.n_blades
        xi_full, cos_xi, sin_xi = self._xi_trig(pitch)
        # the root flap moment is reported from the spanwise distribution below
        T, Q, P, _ = rotor_totals(Np, Tp, n_blades=B, w_thrust=self._wT, w_torque=self._wQ,
                                  w_flap=None, xi=xi_full[0], omega=omega)
        T, Q, P = float(T), float(Q), float(P)
        nsec, n = self.n_sectors, self.n_interior
        # every station quantity in one array (rows spanwise.ROWS); the sector means of its
        # load rows now (the same floats as the means of all rows, taken by the record)
        X = np.array([st["a"], st["ap"], phi, st["alpha"], st["cl"], st["cd"], st["F"], st["W"],
                      Np, Tp, ctx.vx, ctx.vy], dtype=float)
        # (ndarray.mean's sum and division by the count, without its dispatch)
        loads = X[8:10] if nsec == 1 else np.add.reduce(X[8:10].reshape(2, nsec, n), 1) / nsec
        # the flap moments' quadratures (ndarray.dot: the product of @, less dispatch); of the
        # moment itself only the root's now, in floats (the same products and sum as the
        # spanwise array's first entry)
        fN, fT = self._flap.dot(loads[0]), self._flap.dot(loads[1])
        q = 0.5 * self.rho * V**2
        cp, ct, cq = self.coefficients(P, T, Q, V)
        out = {
            "wind": V, "rotor_speed_rpm": omega / RPM, "pitch_deg": float(np.degrees(pitch)),
            "tsr": omega * self.rotor_radius / V, "power": P, "thrust": T, "torque": Q,
            "cp": cp, "ct": ct, "cq": cq,
            "root_flap_moment": float(fN[0]) * float(cos_xi[0]) + float(fT[0]) * float(sin_xi[0]),
            "converged": converged, "windmill": windmill, "parked": parked_all,
            "solve_time": elapsed, "fallback": fell_back,
        }
        # the station record on first access where none of it can be non-finite, else now
        # (it may mark stations no-root and the point not converged)
        rec, flat = self._spanwise, X.ravel()
        if windmill and rec.deferrable(flat.dot(flat), q * 2 * np.pi):
            out["stations"] = StationResults.deferred(
                lambda: rec.build(pitch, X, fN, fT, cos_xi, sin_xi, q, None, {}))
        else:
            out["stations"] = rec.build(pitch, X, fN, fT, cos_xi, sin_xi, q, region, out)
        out["phi_points"] = np.asarray(phi)
        return OperatingPointResult.assemble(out)

    def _xi_trig(self, pitch) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """ξ = β₀ + β_e + θ over the full span at this pitch, its cosine and sine (A.81);
        the last pitch's kept (points of a sweep mostly share one)."""
        last = self.__dict__.get("_xi_last")
        if (last is None or not last[0] == pitch
                or math.copysign(1.0, last[0]) != math.copysign(1.0, pitch)):
            xi = self._xi_full_unpitched + pitch
            trig = (xi, np.cos(xi), np.sin(xi))
            for v in trig:
                v.setflags(write=False)
            last = self._xi_last = (pitch, *trig)
        return last[1:]


@dataclass(frozen=True)
class Surface:
    """C_P, C_T, C_Q over a grid of tip-speed ratio (rows) and pitch (columns) at one wind speed."""

    tsr: np.ndarray
    pitch_deg: np.ndarray
    wind: float
    cp: np.ndarray
    ct: np.ndarray
    cq: np.ndarray
    converged: np.ndarray
    windmill: np.ndarray
    solve_time: float


def surface(model: BEMTModel, tsr: ArrayLike, pitch_deg: ArrayLike, wind: float, *,
            progress: Callable[[int, int], None] | None = None) -> Surface:
    """C_P/C_T/C_Q surfaces over a tip-speed-ratio × pitch grid at one wind speed.

    The grid is solved by :meth:`BEMTModel.solve_many` (vectorised float Newton, every
    point verified; points that fail the check are re-solved one by one with
    bracketing). ``progress`` is an optional callable ``progress(done, total)``.
    """
    tsr = np.asarray(tsr, float)
    pitch_deg = np.asarray(pitch_deg, float)
    if tsr.ndim != 1 or pitch_deg.ndim != 1 or tsr.size == 0 or pitch_deg.size == 0:
        raise InputError("tsr and pitch must be non-empty 1-D grids", field="tsr/pitch")
    if np.any(tsr < 0) or not np.all(np.isfinite(tsr)):
        raise InputError("tip-speed ratios must be >= 0", field="tsr", value=float(tsr.min()))
    t0 = time.perf_counter()
    lam, th = np.meshgrid(tsr, pitch_deg, indexing="ij")
    rpm = lam.ravel() * wind / model.rotor_radius / RPM
    out = model.solve_many(np.full(rpm.size, float(wind)), rpm, th.ravel(), progress=progress)
    shape = (tsr.size, pitch_deg.size)
    return Surface(tsr=tsr, pitch_deg=pitch_deg, wind=float(wind), cp=out.cp.reshape(shape),
                   ct=out.ct.reshape(shape), cq=out.cq.reshape(shape),
                   converged=out.converged.reshape(shape), windmill=out.windmill.reshape(shape),
                   solve_time=time.perf_counter() - t0)
