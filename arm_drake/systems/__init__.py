"""Systems layer: controllers as Drake diagrams with named ports, the closed loop, graphviz export."""
