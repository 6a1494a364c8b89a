"""uicfit: identification of the UIC double-link suspension and the Hbbills 311 wagon simulator.

Functions (SI units throughout): read_measurement, fit, simulate_rig, wagon_run, critical_speed,
contact_table; uicfit.Error
carries the CLI's messages (file, line, what was expected).
"""
from ._uicfit import Error, contact_table, critical_speed, fit, read_measurement, simulate_rig, wagon_run

__all__ = ["Error", "contact_table", "critical_speed", "fit", "read_measurement", "simulate_rig", "wagon_run"]
