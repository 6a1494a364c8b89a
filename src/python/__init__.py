"""uicfit: identification of the UIC double-link suspension and the Hbbills 311 wagon simulator.

Functions (SI units throughout): read_measurement, find_tests, fit, fit_arrays, simulate_rig, wagon_run,
critical_speed, contact_table, read_profile, check_parameters, design (test planning, with the CLI's
option strings and units), set_verbosity (the numerical libraries'
own log lines, off by default); the class Registry (a registry of fits: list, show, trend, current, check, add). Arrays come out without copies (numpy views of the results' own
storage). Exceptions: uicfit.Error is the base of all (a RuntimeError), with the CLI's messages;
uicfit.InputError (also a ValueError) is bad input, with .file, .line, .column (1-based numbers) and .key (the key path,
column header, dataset or option by name), each None where unknown;
uicfit.NumericalError a solver or optimiser failure.
"""
from ._uicfit import (Error, InputError, NumericalError, Registry, check_parameters, design, contact_table, critical_speed, find_tests, fit, fit_arrays,
                      read_measurement, read_profile, set_verbosity, simulate_rig, wagon_run)

__all__ = ["Error", "InputError", "NumericalError", "Registry", "check_parameters", "design", "contact_table", "critical_speed", "find_tests", "fit", "fit_arrays",
           "read_measurement", "read_profile", "set_verbosity", "simulate_rig", "wagon_run"]
