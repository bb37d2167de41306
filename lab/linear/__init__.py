"""Small-perturbation linear models, modes, transfer functions and responses (Cook ch. 4-7).

Everything here takes numbers, matrices and tables (no simulator), so it runs unchanged on
identified models; JSBSim's linearisation lives in :mod:`lab.flight.linearise`.
"""
from lab.linear.augment import (state_combination, with_alpha, with_beta, with_engine_lag,
                                with_flight_path_angle, with_height, with_normal_acceleration,
                                with_output)
from lab.linear.model import (LATERAL_STATES, LONGITUDINAL_STATES, LinearModel, default_units,
                              from_matrices, lateral_from_dimensional, lateral_from_dimensionless,
                              longitudinal_from_dimensional, longitudinal_from_dimensionless)
from lab.linear.modelfile import model_from_dict, read_model_file, write_model_file
from lab.linear.modes import (MODE_NAMES, ModalAnalysis, Mode, analyse, characteristic_polynomial,
                              modal_analysis, mode_parameters)
from lab.linear.responses import (ClosedFormStep, Response, closed_form_step, final_value, forced,
                                  impulse, initial_value, steady_state, step)
from lab.linear.tf import FactoredTF, factor_roots, factored_tf, transfer_function, transfer_functions

__all__ = [
    "LinearModel", "from_matrices", "longitudinal_from_dimensional",
    "longitudinal_from_dimensionless", "lateral_from_dimensional", "lateral_from_dimensionless",
    "LONGITUDINAL_STATES", "LATERAL_STATES", "default_units",
    "Mode", "ModalAnalysis", "modal_analysis", "analyse", "mode_parameters",
    "characteristic_polynomial", "MODE_NAMES",
    "FactoredTF", "factored_tf", "transfer_function", "transfer_functions", "factor_roots",
    "Response", "step", "impulse", "forced", "steady_state", "initial_value", "final_value",
    "closed_form_step", "ClosedFormStep",
    "with_output", "with_normal_acceleration", "with_alpha", "with_beta", "with_height",
    "with_flight_path_angle", "with_engine_lag", "state_combination",
    "read_model_file", "model_from_dict", "write_model_file",
]
