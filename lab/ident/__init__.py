"""System identification from flight records: modes, derivatives and frequency responses.

Everything here takes records, tables and arrays (no simulator), so it runs unchanged on real
flight-test data.
"""
from lab.ident.equation_error import EquationErrorResult, IdentifiedMode, equation_error
from lab.ident.filter_error import FilterErrorResult, filter_error, filter_error_from_equation_error
from lab.ident.modal import MODE_BANDS, MODE_CHANNELS, ModalEstimate, identify_modal
from lab.ident.output_error import OutputErrorResult, output_error, output_error_from_equation_error

__all__ = ["equation_error", "EquationErrorResult", "IdentifiedMode", "output_error", "OutputErrorResult",
           "output_error_from_equation_error", "identify_modal", "ModalEstimate", "MODE_BANDS",
           "MODE_CHANNELS", "filter_error", "filter_error_from_equation_error", "FilterErrorResult"]
