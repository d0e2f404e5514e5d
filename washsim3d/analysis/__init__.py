"""The analysis floor: what studies and viz both read from a recorded run.

``signals`` (derived time series and foot states), ``windows`` (revolution and step
windows, the 1x fits over them) and ``summary`` (the summary sections of a run: walk,
margins, forces, strikes, energy). It reads recorded signals, never the MjModel, and sits
between ``sim`` and ``viz`` in the layers of DESIGN.md.
"""
