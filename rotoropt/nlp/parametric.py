"""CasADi functions of the built SAND problem whose ``p`` ends with the polar table.

:class:`ParametricFunction` appends the table to the problem's own parameters, and
calls the function on numbers through a CasADi function buffer bound to numpy arrays
(:meth:`ParametricFunction.evaluate`), one per thread.
"""

from __future__ import annotations

import threading

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike


class ParametricFunction:
    """A CasADi function (an IPOPT solver, or the problem's values) whose ``p`` input ends
    with the polar table: called with the problem's parameters alone, it appends the
    table. Everything else passes through.

    The full vector is a copy of one DM template with the leading entries set: CasADi's
    ``vertcat`` of a table-sized DM, or a conversion from numpy, would each cost more
    than a re-solve.
    """

    def __init__(self, fn: ca.Function, n_p: int, table: ca.DM) -> None:
        self.fn = fn
        self.n_p = int(n_p)
        self.table = table
        self._template = ca.vertcat(ca.DM.zeros(self.n_p), table)
        self._local = threading.local()

    def append(self, p: ArrayLike) -> ca.DM | ca.MX:
        """(p, table) for the problem's parameters ``p``."""
        if isinstance(p, (ca.MX, ca.SX)):
            return ca.vertcat(p, self.table)
        p = np.asarray(p, float).reshape(-1)
        if p.size != self.n_p:
            raise ValueError(f"{p.size} parameters given, the problem has {self.n_p}")
        out = ca.DM(self._template)
        out.nz[0:self.n_p] = p
        return out

    def __call__(self, *args, **kw):
        if args:  # positional: (x, p, ...) as a CasADi function takes them
            args = (args[0], self.append(args[1]), *args[2:])
        if "p" in kw:
            kw["p"] = self.append(kw["p"])
        return self.fn(*args, **kw)

    def call(self, args: dict) -> dict:
        return self.fn.call(dict(args, p=self.append(args["p"])))

    def evaluate(self, args: dict[str, ArrayLike]) -> dict[str, np.ndarray]:
        """The function on numbers: ``args`` by input name (the problem's ``p``; inputs
        not given take their defaults), outputs as flat float arrays by name.

        The same call as :meth:`__call__`, through a CasADi function buffer that reads
        and writes numpy arrays in place: a DM argument is copied several times on its way
        into a call, which for the table-sized ``p`` costs about as much as a warm
        re-solve's iterations. After an IPOPT solver's call, :meth:`stats` are this call's.
        """
        buf = getattr(self._local, "buffer", None)
        if buf is None:
            buf = self._local.buffer = _Buffer(self.fn, self._template)
        out = buf.evaluate(args, self.n_p)
        self._local.stats = buf.stats() if buf.solver else None
        return out

    def stats(self) -> dict:
        """The last call's statistics (this thread's :meth:`evaluate` of a solver, else
        the function's)."""
        st = getattr(self._local, "stats", None)
        if st is not None:
            self._local.stats = None
            return st
        return self.fn.stats()

    def __getattr__(self, name: str):
        if name in {"fn", "_local", "_template", "n_p", "table"}:
            raise AttributeError(name)  # not yet set (unpickling): never the function's
        return getattr(self.fn, name)


_COUNTERS = ("n_call_", "t_wall_", "t_proc_")


class _Buffer:
    """One thread's numpy arguments and results of a CasADi function, bound to a
    ``Function.buffer``: the function reads and writes them in place."""

    def __init__(self, fn: ca.Function, template: ca.DM) -> None:
        self.buffer, self.run = fn.buffer()
        self.name = fn.name()
        self.solver = fn.is_a("Nlpsol", True)
        self.names = fn.name_in()
        self.defaults = [float(fn.default_in(i)) for i in range(fn.n_in())]
        self.args = [np.full(fn.nnz_in(i), d) for i, d in enumerate(self.defaults)]
        if "p" in self.names:
            self.args[self.names.index("p")] = np.array(template.nonzeros(), float)
        self.index = {n: i for i, n in enumerate(self.names)}
        self.outs = {n: np.empty(fn.nnz_out(i)) for i, n in enumerate(fn.name_out())}
        for i, a in enumerate(self.args):
            self.buffer.set_arg(i, memoryview(a))
        for i, a in enumerate(self.outs.values()):
            self.buffer.set_res(i, memoryview(a))
        self.given: set[int] = set()
        self.counters: dict[str, float] = {}

    def evaluate(self, args: dict[str, ArrayLike], n_p: int) -> dict[str, np.ndarray]:
        given = set()
        for name, value in args.items():
            i = self.index[name]
            a = self.args[i]
            v = np.asarray(value, float).reshape(-1)
            if name == "p":
                if v.size != n_p:
                    raise ValueError(f"{v.size} parameters given, the problem has {n_p}")
                a[:n_p] = v
            else:
                a[:] = v
            given.add(i)
        for i in self.given - given:  # given last time, not now: back to the default
            if self.names[i] == "p":
                self.args[i][:n_p] = self.defaults[i]
            else:
                self.args[i].fill(self.defaults[i])
        self.given = given
        self.run()
        if self.buffer.ret():  # what a DM call raises on (nlpsol's failures are statuses)
            raise RuntimeError(f"{self.name} failed to evaluate")
        return {n: a.copy() for n, a in self.outs.items()}

    def stats(self) -> dict:
        """The last call's statistics, taken after each call of a solver: a buffer's
        counters and timers of the functions it calls add up over its calls (its memory is
        set up once), and the last call's are the difference from the call before."""
        st = self.buffer.stats()
        now = {k: v for k, v in st.items() if k.startswith(_COUNTERS)}
        before, self.counters = self.counters, now
        st.update({k: v - before.get(k, 0) for k, v in now.items()})
        return st
