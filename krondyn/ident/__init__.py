"""Identification: the regressor τ = Y θ (:mod:`.regressor`), base parameters, and estimation (:mod:`.identify`)."""
