"""Exact derivatives of the track model: the CasADi twin and dual-number sensitivities."""
