"""Names the schema and the command line share (no imports: the CLI reads them before anything heavy)."""

NUM_JOINTS = 3
ROTOR_MODELS = ("full", "reflected")
#: Linear-model sources and operating points (the model layer implements them).
SOURCES = ("eq15", "symbolic-as-printed", "symbolic", "drake")
POINTS = ("report", "equilibrium")
#: The plants a loop runs on (the systems layer builds them) and the report's two diagrams.
PLANTS = ("linear", "nonlinear")
REPORT_DIAGRAMS = ("sf", "obc")
#: What ``animate`` records (the experiments layer runs them).
ANIMATIONS = ("step", "disturbance", "tracking")
