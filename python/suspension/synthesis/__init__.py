"""LMI synthesis and analysis of the thesis's controllers (cvxpy + Clarabel), each result
verified independently of the solver."""

from ..errors import SynthesisError
from .delay_partitioned import (
    analyze_delay_partitioned_state_feedback,
    delay_partitioned_state_feedback,
)
from .design import Design, load_design
from .fault_tolerant import analyze_fault_tolerant_state_feedback, fault_tolerant_state_feedback
from .fuzzy import analyze_fuzzy_state_feedback, fuzzy_state_feedback
from .lmi import MARGIN, Scaling, Verification
from .output_feedback import analyze_output_feedback, output_feedback
from .samples import BoundSamples, certified_bound_samples
from .sliding import analyze_sliding_mode_design, check_surface, sliding_mode_design
from .state_feedback import analyze_state_feedback, state_feedback

__all__ = [
    "MARGIN",
    "BoundSamples",
    "Design",
    "Scaling",
    "SynthesisError",
    "Verification",
    "analyze_delay_partitioned_state_feedback",
    "analyze_fault_tolerant_state_feedback",
    "analyze_fuzzy_state_feedback",
    "analyze_output_feedback",
    "analyze_sliding_mode_design",
    "analyze_state_feedback",
    "certified_bound_samples",
    "check_surface",
    "delay_partitioned_state_feedback",
    "output_feedback",
    "sliding_mode_design",
    "fault_tolerant_state_feedback",
    "fuzzy_state_feedback",
    "load_design",
    "state_feedback",
]
