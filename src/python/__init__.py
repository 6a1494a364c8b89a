"""uicfit: identification of the UIC double-link suspension and the Hbbills 311 wagon simulator.

Functions (SI units throughout): read_measurement, fit, simulate_rig, wagon_run; uicfit.Error
carries the CLI's messages (file, line, what was expected).
"""
from ._uicfit import Error, fit, read_measurement, simulate_rig, wagon_run

__all__ = ["Error", "fit", "read_measurement", "simulate_rig", "wagon_run"]
