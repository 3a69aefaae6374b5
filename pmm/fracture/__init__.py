"""Fracture: the maximum tangential stress criterion and stress intensity factors at crack tips."""

from .criterion import equivalent_sif, kink_angle, max_sigma_theta, sigma_theta
from .sif import TipIntegrals, interaction_integrals, stress_intensity, williams_fields

__all__ = ["equivalent_sif", "kink_angle", "max_sigma_theta", "sigma_theta", "TipIntegrals",
           "interaction_integrals", "stress_intensity", "williams_fields"]
