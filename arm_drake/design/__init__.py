"""Design layer: analysis (controllability, stability), placement, observer, LQR, the scenario's design."""
