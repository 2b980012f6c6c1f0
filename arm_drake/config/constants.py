"""Names the schema and the command line share (no imports: the CLI reads them before anything heavy)."""

NUM_JOINTS = 3
ROTOR_MODELS = ("full", "reflected")
#: Linear-model sources and operating points (the model layer implements them).
SOURCES = ("eq15", "symbolic-as-printed", "symbolic", "drake")
POINTS = ("report", "equilibrium")
