"""Experiments layer: step metrics, Simulator runs, the Fig5 comparison, parallel execution."""
