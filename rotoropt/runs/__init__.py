"""Runs end to end: problem → solve → independent check → results on disk.

Read top to bottom: :mod:`~rotoropt.runs.records` (verdicts, the design record),
:mod:`~rotoropt.runs.model` (the problem's rotor and model), :mod:`~rotoropt.runs.verify`
(the float re-analysis and the fresh-model check), :mod:`~rotoropt.runs.designfiles` and
:mod:`~rotoropt.runs.designsummary` (what a design writes and reports),
:mod:`~rotoropt.runs.schedulenlp` and :mod:`~rotoropt.runs.schedulesummary` (the same for
schedules), :mod:`~rotoropt.runs.schedule` (:class:`~rotoropt.runs.schedule.ScheduleRun`)
and :mod:`~rotoropt.runs.design` (:class:`~rotoropt.runs.design.DesignRun` and
:func:`~rotoropt.runs.design.run_problem`, which runs any problem file).
"""
