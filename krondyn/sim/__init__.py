"""Simulation: stepping SciPy's integrators (:mod:`.integrate`) under the controllers and references of :mod:`.control`."""
