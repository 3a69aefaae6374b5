"""Closed-form integrals of the manifold method on pieces and boundary edges (numpy only)."""
