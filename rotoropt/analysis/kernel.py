"""The compiled per-station BEMT kernel: one station's φ and data → R, dR/dφ and its quantities.

:class:`StationKernel` is the operating-point analysis's compiled core. Its CasADi function

``bemt_station(phi, geo, flow, polar) -> out``

evaluates one station at one inflow angle with the equations of
:func:`rotoropt.bemt.station_state` (A.55, A.71–A.76 — the same code as every other solver):

* ``phi`` (1): inflow angle φ (rad);
* ``geo`` (:data:`GEOMETRY`, 11 rows): span position s, chord, twist, elastic twist,
  solidity, cone, stall angle, t/c, and the rotor's B, R, R_hub — fixed per blade;
* ``flow`` (:data:`FLOW`, 4 rows): pitch (rad), Vx, Vy (m/s) and α₀, the angle of attack
  at which ``polar`` was evaluated;
* ``polar`` (:data:`POLAR`, 4 rows): C_L, C_D and their slopes dC/dα at α₀;
* ``out`` (:data:`OUTPUTS`, 10 rows): R(φ), dR/dφ, a, a', F, k, α, C_L, C_D, W.

The polar enters as C(α) = C(α₀) + C'(α₀)(α − α₀). :meth:`StationEvaluator.evaluate`
computes α₀ from φ with the same float operations as the kernel (so α − α₀ = 0 and the
values are the fitted spline's exactly) and the spline values and slopes in numpy
(:meth:`rotoropt.analysis.floatpolar.PiecewiseCubic.with_slopes`): dR/dφ is then the
exact derivative of R through the spline. The kernel holds no polar table, so its
generated code depends only on the equations (the :class:`~rotoropt.bemt.Closure`, and
whether the rotor has a hub radius) — not on the rotor, its polars, the number of
stations, sectors or points: one compilation (:func:`rotoropt.compiled.compile_function`:
C code, disk cache, VM fallback) serves every rotor, operating point and surface.

Not covered (:func:`supported` is False; the analysis keeps its CasADi rootfinder there):
the cascade correction (it evaluates the polar at a second, induction-dependent angle) and
operating-point stall delay.

:meth:`StationKernel.evaluator` evaluates the kernel on ``n_stations`` stations × any
number of copies (sectors × points); the geometry is given once per station. Compiled
(:attr:`StationKernel.fused`), one C call takes up to :data:`CAPACITY` unknowns in
sub-blocks of :data:`SUB` stations, each taking its Newton steps until none of its stations
moves; without a compiler the virtual machine maps blocks of :data:`BLOCK` stations.
"""

from __future__ import annotations

import threading
from functools import cached_property
from types import SimpleNamespace

import casadi as ca
import numpy as np

from rotoropt import compiled
from rotoropt.bemt import Closure, angle_of_attack, station_state
from rotoropt.polars.fit import DEGREE, wrap_angle
from rotoropt.symbolic import Expr, ops

__all__ = ["FLOW", "GEOMETRY", "OUTPUTS", "POLAR", "ROW", "StationEvaluator", "StationKernel",
           "kernel_for", "supported"]

#: Rows of the kernel's ``geo`` input (per station, fixed per blade).
GEOMETRY = ("s", "chord", "twist", "elastic_twist", "sigma", "cone", "alpha_stall", "thickness",
            "B", "R", "R_hub")
#: Rows of the kernel's ``flow`` input (per station and operating point).
FLOW = ("pitch", "vx", "vy", "alpha0")
#: Rows of the kernel's ``polar`` input: the spline values and slopes (per rad) at α₀.
POLAR = ("cl", "cd", "dcl", "dcd")
#: Rows of the kernel's output.
OUTPUTS = ("residual", "slope", "a", "ap", "F", "k", "alpha", "cl", "cd", "W")
ROW = {name: i for i, name in enumerate(OUTPUTS)}
#: Stations per call of the virtual machine's block (the numpy polar's path; padding is
#: discarded).
BLOCK = 64
#: Stations per compiled sub-block: its Newton steps stop on their own once none of its
#: stations moves (NREL 5-MW's 68 unknowns are 9 sub-blocks, 72 station evaluations a step
#: where blocks of 64 took 128; 8 measured a little faster than 16, 32 slower).
SUB = 8
#: Sub-blocks per compiled call; those past the unknowns are skipped.
SUBS = 32
#: Unknowns (stations × sectors) per compiled call.
CAPACITY = SUB * SUBS
#: The compiled kernel's optimisation flag: -O3 runs its steps 10–25 % faster than -O2 (the
#: same numbers: no flag that contracts or reorders floating-point operations), for about
#: 1.5 times the compile time.
OPTIMISE = "-O3"
#: Blocks per call of the mapped block function.
MAP_BLOCKS = 16
#: Capacity of the compiled polar's piece table and of its knot list (doubles): a rotor
#: whose pieces do not fit keeps the numpy polar.
TABLE, LEFT = 1 << 20, 1024
#: Newton steps inside one compiled call (from the a = 1/3 guess most stations need 4–6).
NEWTON_STEPS = 8
#: |R| below which a station takes no further step.
NEWTON_TOL = 1e-13


def supported(closure: Closure, polar) -> bool:
    """Whether the kernel covers this model: no cascade correction, no operating-point stall
    delay (both evaluate the polar where the kernel's inputs do not reach)."""
    return not closure.cascade and getattr(polar, "stall_delay", None) is None


class _LinearPolar:
    """The polar callable station_state reads inside the kernel: C(α₀) + C'(α₀)(α − α₀)."""

    stall_delay = None

    def __init__(self, pol, alpha0):
        self.pol = pol
        self.alpha0 = alpha0

    def __call__(self, alpha):
        d = alpha - self.alpha0
        return self.pol[0] + self.pol[2] * d, self.pol[1] + self.pol[3] * d


class _HubRadius(ca.SX):
    """The hub radius as a kernel input that still answers ``R_hub > 0`` (the loss models'
    switch for a hub loss) with the Python bool the kernel was built for."""

    def __init__(self, x: ca.SX, positive: bool) -> None:
        super().__init__(x)
        self.positive = positive

    def __gt__(self, other):
        if isinstance(other, (int, float)) and other == 0:
            return self.positive
        return ca.SX.__gt__(self, other)


class StationKernel:
    """The per-station BEMT function of one closure, compiled once.

    The rotor's B, R and R_hub are inputs (rows of ``geo``); only whether R_hub > 0 is
    built in (it switches the hub loss). ``compile`` as
    :func:`rotoropt.compiled.compile_function` (None: the process-wide switch). Use
    :func:`kernel_for` to share one kernel between models.
    """

    def __init__(self, closure: Closure, *, hub: bool, compile: bool | None = None) -> None:
        if closure.cascade:
            raise ValueError("the station kernel does not cover the cascade correction")
        self.closure = closure
        self.hub = bool(hub)
        self._compile = compile

    @cached_property
    def symbolic(self) -> ca.Function:
        """The kernel as an SX function, before compiling (CasADi's virtual machine)."""
        phi = ca.SX.sym("phi")
        geo = ca.SX.sym("geo", len(GEOMETRY))
        flow = ca.SX.sym("flow", len(FLOW))
        pol = ca.SX.sym("polar", len(POLAR))
        g = dict(zip(GEOMETRY, ca.vertsplit(geo)))
        g["R_hub"] = _HubRadius(g["R_hub"], self.hub)
        st = SimpleNamespace(**g)
        pitch, vx, vy, alpha0 = ca.vertsplit(flow)
        s = station_state(phi, st=st, polar=_LinearPolar(ca.vertsplit(pol), alpha0),
                          closure=self.closure, pitch=pitch, vx=vx, vy=vy)
        slope = ca.jacobian(s.residual, phi)
        out = ca.vertcat(s.residual, slope, s.a, s.ap, s.F, s.k, s.alpha, s.cl, s.cd, s.W)
        return ca.Function("bemt_station", [phi, geo, flow, pol], [out],
                           ["phi", "geo", "flow", "polar"], ["out"])

    @cached_property
    def fused(self) -> ca.Function:
        """The stations with the polar inside, compiled (or None when compiling is off or fails).

        ``bemt_eval_x256(phi, geo, flow[3], section, n_int, drag, table, left, stepping,
        count)`` → φ after :data:`NEWTON_STEPS` Newton steps from ``phi`` (none if
        ``stepping`` is 0) and the 10 outputs there, for the first ``count`` unknowns (in
        sub-blocks of :data:`SUB`; the sub-blocks past them are not evaluated, their columns
        are 0, and the padding in the last takes no steps): the spline
        values and slopes at α₀ = φ − twist − elastic twist − pitch from the cubic pieces
        (``table``, indexed as :func:`polar_table` lays them out, ``left`` the pieces' left
        ends), evaluated as :meth:`PiecewiseCubic.with_slopes` does (the same operations),
        then the stations. The table is an input of fixed size (``TABLE``), so the code is
        the same for every rotor; in CasADi's virtual machine its lookup would copy the
        table on every call, so without a compiler the evaluator keeps the numpy polar."""
        if not compiled.enabled(self._compile):
            return None
        n_int, drag, stepping = ca.MX.sym("n_int"), ca.MX.sym("drag"), ca.MX.sym("stepping")
        table, left = ca.MX.sym("table", TABLE), ca.MX.sym("left", LEFT)
        shared = [n_int, drag, table, left, stepping]
        sub = self._sub_steps(*shared)
        # SUBS sub-blocks in one call, each behind a switch on ``count`` (the number of
        # unknowns): those past the unknowns cost nothing, and a padding station
        # (``live`` 0) takes no step, so it keeps no sub-block stepping. The generated
        # code hands every sub-block the table by pointer (a CasADi map would copy an
        # input its calls share)
        skip = ca.Function("bemt_sub_skip", sub.mx_in(),
                           [ca.MX(ca.DM.zeros(len(OUTPUTS) + 1, SUB))])
        switch = ca.Function.if_else("bemt_sub_switch", sub, skip)
        phi = ca.MX.sym("phi", 1, CAPACITY)
        geo = ca.MX.sym("geo", len(GEOMETRY), CAPACITY)
        flow = ca.MX.sym("flow", 3, CAPACITY)
        sec = ca.MX.sym("section", 1, CAPACITY)
        count = ca.MX.sym("count")
        parts = []
        for k in range(SUBS):
            sl = slice(k * SUB, (k + 1) * SUB)
            live = ca.DM(np.arange(k * SUB, (k + 1) * SUB)).T < count
            parts.append(switch(count > k * SUB, phi[:, sl], geo[:, sl], flow[:, sl],
                                sec[:, sl], live, *shared))
        fn = ca.Function(f"bemt_eval_x{CAPACITY}",
                         [phi, geo, flow, sec, *shared, count], [ca.horzcat(*parts)])
        out_fn = compiled.compile_function(fn, enabled=self._compile, optimise=OPTIMISE)
        return None if out_fn is fn else out_fn

    def _sub_steps(self, n_int, drag, table, left, stepping) -> ca.Function:
        """One sub-block of :data:`SUB` stations: the polar from the table, the stations,
        and the Newton steps of its ``live`` stations, as an MX function (inputs as
        :attr:`fused`'s, ``live`` in place of ``count``)."""
        phi = ca.MX.sym("phi", 1, SUB)
        geo = ca.MX.sym("geo", len(GEOMETRY), SUB)
        flow = ca.MX.sym("flow", 3, SUB)
        sec = ca.MX.sym("section", 1, SUB)
        live = ca.MX.sym("live", 1, SUB)
        g = dict(zip(GEOMETRY, ca.vertsplit(geo)))
        alpha0 = phi - g["twist"] - g["elastic_twist"] - flow[0, :]
        x = wrap_angle(alpha0).T
        i = ca.fmin(ca.fmax(ca.low(left, x, {"lookup_mode": "binary"}), 0), n_int - 1)
        d = x - left[i]
        vals = []
        for k in range(2):  # C_L, log C_D: Horner for the value and, a step behind, the slope
            base = (sec.T * 2 + k) * (DEGREE + 1) * n_int + i
            y, dy = table[base], 0.0 * d
            for pw in range(1, DEGREE + 1):
                dy = dy * d + y
                y = y * d + table[base + pw * n_int]
            vals.append((y, dy))
        cd = drag * ca.exp(vals[1][0])
        pol = ca.horzcat(vals[0][0], cd, vals[0][1], cd * vals[1][1]).T
        block = self.symbolic.map(f"bemt_station_x{SUB}", "serial", SUB, [], [])
        out = block(phi, geo, ca.vertcat(flow, alpha0), pol)
        args = [phi, geo, flow, sec, n_int, drag, table, left]
        body = ca.Function("bemt_eval_body", args, [out])
        # NEWTON_STEPS undamped steps first (limited to MAX_STEP, kept in (0, π/2]), then the
        # kernel's outputs at the last iterate: the caller goes on with damped steps where
        # a station has not converged. Once no station of the sub-block moves (or with
        # stepping 0) a step would leave φ as it is: a switch passes φ and the outputs
        # already evaluated there on, the same numbers, without evaluating the sub-block
        # again (at stepping 0 it is evaluated once instead of nine times). One step
        # function called NEWTON_STEPS times: its code is generated once
        data = args[1:]
        xs, o_s = ca.MX.sym("x", 1, SUB), ca.MX.sym("out", len(OUTPUTS), SUB)
        moving_s = ca.MX.sym("moving", 1, SUB)
        r, d = o_s[0, :], o_s[1, :]
        xn = ca.if_else(moving_s, newton_step(xs, r, d), xs)
        inputs = [xs, o_s, moving_s, *data]
        go = ca.Function("bemt_step_go", inputs, [xn, body(xn, *data)])
        stop = ca.Function("bemt_step_stop", inputs, [xs, o_s])
        switch = ca.Function.if_else("bemt_step_switch", go, stop)
        moving = (ca.fabs(r) >= NEWTON_TOL) * live * stepping
        step = ca.Function("bemt_step", [xs, o_s, *data, live, stepping],
                           switch(ca.mmax(moving) > 0, xs, o_s, moving, *data))
        x, o = phi, body(phi, *data)
        for _ in range(NEWTON_STEPS):
            x, o = step(x, o, *data, live, stepping)
        return ca.Function(f"bemt_steps_x{SUB}",
                           [phi, geo, flow, sec, live, n_int, drag, table, left, stepping],
                           [ca.vertcat(x, o)])

    @cached_property
    def block(self) -> ca.Function:
        """:attr:`symbolic` over a block of :data:`BLOCK` stations (the virtual machine's
        path, with the numpy polar)."""
        return self.symbolic.map(f"bemt_station_x{BLOCK}", "serial", BLOCK, [], [])

    @property
    def is_compiled(self) -> bool:
        return self.fused is not None

    def evaluator(self, st, polar) -> StationEvaluator:
        """The kernel on the stations of a station record ``st`` (see
        :class:`rotoropt.analysis.operating.Stations`) with their numpy polar ``polar``
        (:class:`~rotoropt.analysis.floatpolar.NumpyPolar` with its cubic pieces), for any
        number of blocks."""
        return StationEvaluator(self, st, polar)


_KERNELS: dict[tuple, StationKernel] = {}


def kernel_for(closure: Closure, *, R_hub: float) -> StationKernel:
    """The process's one kernel for this closure (and hub loss or not): models share it."""
    key = (closure, float(R_hub) > 0, compiled.enabled())
    k = _KERNELS.get(key)
    if k is None:
        k = _KERNELS[key] = StationKernel(closure, hub=float(R_hub) > 0)
    return k


class _Buffers:
    """Numpy arrays bound to the kernel function's inputs and output (no conversion per call).

    Room for ``size`` unknowns, evaluated ``chunk`` at a time: the compiled function
    (``shared``: its inputs after the per-station ones, the polar table, the stepping flag
    and the sub-block count) takes :data:`CAPACITY` unknowns a call, the same for every
    chunk (the table is passed by pointer); the virtual machine's block function is
    mapped over up to :data:`MAP_BLOCKS` blocks of :data:`BLOCK` stations (creating a
    CasADi map costs time in proportion to its size), one such call per chunk."""

    def __init__(self, fn: ca.Function, size: int, shared: tuple[np.ndarray, ...]) -> None:
        fused = bool(shared)
        if fused:
            self.fn, self.chunk = fn, CAPACITY
        else:
            n_map = min(size // BLOCK, MAP_BLOCKS)
            self.fn = fn if n_map == 1 else fn.map(f"{fn.name()}_map", "serial", n_map, [], [])
            self.chunk = n_map * BLOCK
        # one row per station: CasADi's column-major (rows, size) input is a C-order (size, rows)
        self.phi = np.full((size, 1), 0.5)
        self.geo = np.zeros((size, len(GEOMETRY)))
        for k, v in (("s", 1.0), ("chord", 0.1), ("sigma", 0.01), ("B", 3.0), ("R", 2.0),
                     ("R_hub", 0.5)):
            self.geo[:, GEOMETRY.index(k)] = v  # padding: a harmless station
        self.flow = np.zeros((size, len(FLOW) - fused))
        self.flow[:, 1:3] = 1.0
        # the fused function's section per station, else the numpy polar's values
        self.polar = np.zeros((size, 1 if fused else len(POLAR)))
        if not fused:
            self.polar[:, 0:2] = (1.0, 0.01)
        self.out = np.zeros((size, len(OUTPUTS) + fused))  # fused: φ after its steps first
        self.stations: np.ndarray | None = None  # the station index the geometry rows hold
        self.buf, self._call = self.fn.buffer()
        self._count = shared[-1] if fused else None
        for i, a in enumerate(shared):
            self.buf.set_arg(4 + i, memoryview(a.reshape(-1)))
        self._bind(0)

    def _bind(self, start: int) -> None:
        sl = slice(start, start + self.chunk)
        for i, a in enumerate((self.phi, self.geo, self.flow, self.polar)):
            self.buf.set_arg(i, memoryview(a[sl].reshape(-1)))
        self.buf.set_res(0, memoryview(self.out[sl].reshape(-1)))

    def call(self, n: int) -> None:
        count = self._count
        if n <= self.chunk:
            if count is not None:
                count[0] = n
            self._call()
            return
        for start in range(0, n, self.chunk):
            if count is not None:
                count[0] = min(n - start, self.chunk)
            self._bind(start)
            self._call()
        self._bind(0)


def polar_table(pieces) -> tuple[np.ndarray, ...] | None:
    """The compiled polar's inputs (n_int, drag, table, left, stepping = 0, count) from a
    :class:`~rotoropt.analysis.floatpolar.PiecewiseCubic`, or None if they do not fit:
    ``table[((section · 2 + output) · 4 + power) · n_int + interval]`` (C_L, then log C_D;
    highest power first), ``left`` padded with a value above every angle."""
    n_int = pieces.n_int
    n_pow = len(pieces.cl_pow)
    n_sec = pieces.cl_pow[0].size // n_int
    if n_sec * 2 * n_pow * n_int > TABLE or n_int > LEFT or n_pow != DEGREE + 1:
        return None
    both = np.stack([np.stack(pieces.cl_pow), np.stack(pieces.lcd_pow)])  # (out, pow, sec·int)
    flat = both.reshape(2, n_pow, n_sec, n_int).transpose(2, 0, 1, 3).ravel()
    table = np.zeros(TABLE)
    table[:flat.size] = flat
    left = np.full(LEFT, 1e30)
    left[:n_int] = pieces.left
    return (np.array([float(n_int)]), np.array([float(pieces.drag_factor)]), table, left,
            np.zeros(1), np.zeros(1))


class StationEvaluator:
    """:class:`StationKernel` on fixed stations, for any number of them (sectors × points).

    ``evaluate(phi, pitch, vx, vy, index)``: φ, pitch, Vx, Vy of each unknown and the
    station it belongs to (``index``; default: all stations, repeated block after block
    to the length of φ) → the (10, len(φ)) outputs (rows :data:`OUTPUTS`).
    """

    def __init__(self, kernel: StationKernel, st, polar) -> None:
        self.kernel = kernel
        self.n_stations = int(np.size(st.s))
        rows = [np.broadcast_to(np.asarray(getattr(st, k), float), (self.n_stations,))
                for k in GEOMETRY]
        self.geo = np.ascontiguousarray(np.vstack(rows).T)  # (station, row)
        self.twist = np.asarray(st.twist, float)
        self.elastic_twist = np.asarray(st.elastic_twist, float)
        # the polar as cubic pieces (PiecewiseCubic) and each station's section
        self.pieces = polar.pieces
        self.sections = np.asarray(polar.index, int)
        self._buffers: dict[int, _Buffers] = {}
        self._tiles: dict[int, tuple] = {}
        # the bound buffers and the table's stepping flag are shared state: one call at a
        # time (threads of a Dask worker may solve on one model)
        self._lock = threading.RLock()
        # compiled: the polar inside the kernel call; else the numpy polar and the SX block
        self._shared = polar_table(self.pieces) if kernel.is_compiled else None
        self._fn = kernel.block if self._shared is None else kernel.fused

    @property
    def is_compiled(self) -> bool:
        """Whether evaluations run compiled code (polar included)."""
        return self._shared is not None

    def _bound(self, n: int) -> _Buffers:
        if self._shared is not None:  # compiled: whole calls of CAPACITY unknowns
            size = -(-n // CAPACITY) * CAPACITY
        else:  # few distinct sizes: powers of two blocks up to a map, then whole maps
            n_blocks = -(-n // BLOCK)
            size = BLOCK * (1 << (n_blocks - 1).bit_length() if n_blocks <= MAP_BLOCKS
                            else -(-n_blocks // MAP_BLOCKS) * MAP_BLOCKS)
        b = self._buffers.get(size)
        if b is None:
            if len(self._buffers) > 16:
                self._buffers.clear()
                self._tiles.clear()
            b = self._buffers[size] = _Buffers(self._fn, size, self._shared or ())
        return b

    def subset_index(self, n: int, act: np.ndarray) -> np.ndarray:
        """The station of each of the unknowns ``act`` of ``n`` (all stations repeated)."""
        return act % self.n_stations

    def _tiled(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(index, twist, elastic twist, section) of all stations repeated to ``n`` unknowns."""
        t = self._tiles.get(n)
        if t is None:
            index = np.tile(np.arange(self.n_stations), n // self.n_stations)
            t = self._tiles[n] = (index, self.twist[index], self.elastic_twist[index],
                                  self.sections[index])
        return t

    def evaluate(self, phi: np.ndarray, pitch, vx: np.ndarray, vy: np.ndarray,
                 index: np.ndarray | None = None) -> np.ndarray:
        with self._lock:
            b = self._evaluate(phi, pitch, vx, vy, index)
            return b.out[:phi.size, self._shared is not None:].T.copy()

    def _evaluate(self, phi, pitch, vx, vy, index) -> _Buffers:
        """Fill the bound inputs, call, and return the buffers (the outputs in ``out``)."""
        n = phi.size
        b = self._bound(n)
        fused = self._shared is not None
        if index is None:
            index, tw, el, sec = self._tiled(n)
            # the geometry and (fused) each station's section rows stay bound while the
            # same stations are evaluated again (b.stations)
            rebind, b.stations = b.stations is not index, index
        else:
            sec = self.sections[index]
            if not fused:
                tw, el = self.twist[index], self.elastic_twist[index]
            rebind, b.stations = True, None
        if rebind:
            b.geo[:n] = self.geo[index]
            if fused:
                b.polar[:n, 0] = sec
        b.phi[:n, 0] = phi
        b.flow[:n, 0] = pitch
        b.flow[:n, 1] = vx
        b.flow[:n, 2] = vy
        if not fused:
            # the kernel's own α (same operations, same order): α − α₀ is exactly 0 there
            alpha0 = angle_of_attack(phi, tw, pitch, el, 0.0)
            b.flow[:n, 3] = alpha0
            for j, v in enumerate(self.pieces.with_slopes(alpha0, sec)):
                b.polar[:n, j] = v
        b.call(n)
        return b

    def steps(self, phi: np.ndarray, pitch, vx: np.ndarray, vy: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray] | None:
        """Compiled: :data:`NEWTON_STEPS` Newton steps of every station in one call, and the
        outputs there (the stations repeated to the length of φ); None if not compiled."""
        if self._shared is None:
            return None
        n = phi.size
        with self._lock:
            stepping = self._shared[-2]
            stepping[0] = 1.0
            try:
                b = self._evaluate(phi, pitch, vx, vy, None)
            finally:
                stepping[0] = 0.0
            return b.out[:n, 0].copy(), b.out[:n, 1:].T.copy()


#: Lower end of the windmill region for Newton (rad), as the float solvers.
EPS = 1e-7
#: Largest Newton step (rad): a step past a nearby pole of R(φ) is cut.
MAX_STEP = 0.2


def newton_step(x: Expr, r: Expr, slope: Expr) -> Expr:
    """The safeguarded Newton step of every station, on numbers and symbols alike (the
    compiled steps of :meth:`StationKernel.fused` and the damped iteration of
    :func:`newton` take the same): x − r/slope with the step limited to ±``MAX_STEP``
    (0 where it is NaN), then kept inside (0, π/2] by halving the distance to the nearer
    end."""
    m = ops(x, r, slope)
    dx = -r / slope
    dx = m.where(dx == dx, dx, 0.0)
    xn = x + m.fmin(m.fmax(dx, -MAX_STEP), MAX_STEP)
    xn = m.where(xn <= 0.0, 0.5 * x, xn)
    return m.where(xn > np.pi / 2, 0.5 * (x + np.pi / 2), xn)


def newton(ev: StationEvaluator, phi0: np.ndarray, pitch, vx: np.ndarray, vy: np.ndarray, *,
           tol: float = 1e-13, max_iter: int = 30, halvings: int = 3
           ) -> tuple[np.ndarray, np.ndarray]:
    """Damped Newton on every station's windmill residual at once.

    Compiled, the first :data:`NEWTON_STEPS` steps of every station run in one call
    (:meth:`StationEvaluator.steps`); the iteration below then only finishes the stations
    that have not converged, one kernel call per step.

    Each station's R(φ) depends on its own φ only (diagonal Jacobian; dR/dφ is the
    kernel's exact slope). The step is limited to ``MAX_STEP``, kept inside (0, π/2] by
    halving the distance to the nearer end, and halved up to ``halvings`` times where it
    does not reduce |R| (a line search). A station stops once |R| < ``tol``, its step
    vanishes or R is not finite; only the others are evaluated again. Nothing here proves
    the branch: the caller checks the roots in floats and brackets whatever fails.
    ``pitch`` is one value or one per unknown; the unknowns are ``ev``'s stations repeated.

    Returns (φ, the kernel's outputs at φ).
    """
    x = np.where(np.isfinite(phi0), np.asarray(phi0, float), np.pi / 4)
    np.minimum(np.maximum(x, EPS, out=x), np.pi / 2, out=x)  # np.clip, less overhead
    first = ev.steps(x, pitch, vx, vy)  # compiled: the first steps in one call
    x, out = first if first is not None else (x, ev.evaluate(x, pitch, vx, vy))
    act = None  # every unknown active: no gathers
    for _ in range(max_iter):
        r = out[0] if act is None else out[0, act]
        keep = np.abs(r) >= tol  # not converged, and finite
        if not keep.all():
            if not keep.any():
                break
            act = np.flatnonzero(keep) if act is None else act[keep]
            r = r[keep]
        xa = x if act is None else x[act]
        with np.errstate(all="ignore"):
            xn = newton_step(xa, r, out[1] if act is None else out[1, act])
        if act is None:
            args = (pitch, vx, vy)
        else:
            index = ev.subset_index(x.size, act)
            args = (pitch if np.ndim(pitch) == 0 else pitch[act], vx[act], vy[act], index)
        new = ev.evaluate(xn, *args)
        for _ in range(halvings):
            worse = ~(np.abs(new[0]) <= np.abs(r))
            if not worse.any():
                break
            xn = np.where(worse, xa + 0.5 * (xn - xa), xn)
            new = ev.evaluate(xn, *args)
        moved = np.abs(xn - xa) >= 1e-15
        if act is None:
            x, out = xn, new
            if not moved.all():
                act = np.flatnonzero(moved)
        else:
            x[act] = xn
            out[:, act] = new
            act = act[moved]
        if act is not None and not act.size:
            break
    return x, out
