"""Report layer: tables, figures and ``arm-drake reproduce``."""
