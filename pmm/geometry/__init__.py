"""Pure geometry of the manifold method: the math grid, pieces cut from bodies and cracks, covers."""
