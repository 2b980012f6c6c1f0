"""Drake's ``SimulatorConfig`` from the scenario's: the one place a run's integrator settings become Drake's.

The configuration holds its own copy of the struct (:class:`arm_drake.config.simulation.SimulatorConfig`,
so that a scenario loads without Drake); a job sent to a worker carries the fields as a dict. Every run
applies its settings through :func:`apply_simulator_config`.
"""

from __future__ import annotations

#: The fields of Drake's ``SimulatorConfig``, which the configuration's copy has too.
SIMULATOR_FIELDS = ("integration_scheme", "max_step_size", "accuracy", "use_error_control", "target_realtime_rate",
                    "publish_every_time_step", "start_time")


def simulator_fields(config) -> dict:
    """A ``SimulatorConfig`` (the configuration's or Drake's) as a plain dict of its fields."""
    return {n: getattr(config, n) for n in SIMULATOR_FIELDS}


def simulator_config_of(config):
    """Drake's ``SimulatorConfig`` of ``config``: the configuration's struct, a dict of its fields
    (:func:`simulator_fields`, in a worker) or Drake's own (returned as it is)."""
    from pydrake.systems.analysis import SimulatorConfig

    if isinstance(config, SimulatorConfig):
        return config
    return SimulatorConfig(**(config if isinstance(config, dict) else simulator_fields(config)))


def apply_simulator_config(config, simulator) -> None:
    """Drake's ``ApplySimulatorConfig`` of ``config`` (as :func:`simulator_config_of` takes it) to ``simulator``."""
    from pydrake.systems.analysis import ApplySimulatorConfig

    ApplySimulatorConfig(simulator_config_of(config), simulator)


__all__ = ["SIMULATOR_FIELDS", "apply_simulator_config", "simulator_config_of", "simulator_fields"]
