"""The machine: parameters, MJCF names, the compiled model, named accessors, geometry, force
elements (dampers) and the drive. Imports nothing above it (errors, trajectory, units only)."""
