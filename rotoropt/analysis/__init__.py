"""Operating-point analysis: the float reference solver, the CasADi solve, arrays, derivatives, results."""
