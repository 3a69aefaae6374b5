"""Contact on crack faces and between touching bodies: penalty springs, Mohr-Coulomb states."""
