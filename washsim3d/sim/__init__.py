"""The simulator: the one element step and its two bindings, the callback context, the
watchdog, the stepping loop (Simulation) and the SDOF time-domain twin."""
