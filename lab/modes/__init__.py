"""Mode-identification flight tests: fly the excitations, identify the modes, compare with truth."""
from lab.modes.campaign import NOISE_LEVELS, ModesOutcome, ModesPlan, ModeTest, control_activity, run_modes

__all__ = ["NOISE_LEVELS", "ModesPlan", "ModesOutcome", "ModeTest", "run_modes", "control_activity"]
