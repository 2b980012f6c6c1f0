"""Model layer: the URDF, the Drake plant, the symbolic derivation, linear models, the report's printed numbers."""
