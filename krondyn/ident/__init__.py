"""Identification: the regressor τ = Y θ (:mod:`.regressor`), base parameters (:mod:`.base`), excitation (:mod:`.excitation`), estimation (:mod:`.identify`) and its report (:mod:`.report`)."""
