"""smlc: sliding-mode based learning control for repetitive disturbances, from Python.

The C++ core (the real-time kernels, the linear-systems toolkit, the closed-loop simulator) with
python-control's names:

    import smlc
    plant = smlc.c2d(smlc.ss(A, B, C, D), 1e-5, "zoh")
    ctl = smlc.SMLC({"K": 3.2e-5, "Lambda": 1466.08, "KL": 0.096, "N": 25,
                     "period_s": 1 / 60, "sp_over_h": 1.5}, dt=1e-5)
    u, status = ctl.step(0.1)            # one sample (e in um, u in A)
    u, status = ctl.step_many(e_array)   # a numpy array, the loop in C++

Feedback loops of any LTI blocks (smlc.LtiController, with the designers design_pid,
design_notch, ...), the peers' learning blocks (smlc.RC, smlc.AFC) and the IEEJ benchmark
(smlc.benchmark("ieej")).

Errors in a configuration raise smlc.ConfigError (a ValueError) with every problem.
"""
from . import _smlc
from ._errors import ConfigError, Problem
from ._smlc import (AFC, PID, RC, SMLC, LtiController, design_lead_lag, design_lowpass,
                    design_notch, design_peak, design_pid)
from .benchmark import BenchmarkResult, benchmark
from .lti import (FrequencyResponse, StabilityMargins, StateSpace, TimeResponse,
                  TransferFunction, c2d, c2d_with_input_delay, dcgain, feedback,
                  forced_response, frequency_response, impulse_response, pade, pade_ss,
                  parallel, poles, sample_system, series, ss, stability_margins, step_response,
                  tf, zeros)
from .scenario import (PAPER_SCENARIOS, ReproduceResult, RunResult, SweepResult, analyze,
                       reproduce, run, sweep, validate)

__version__ = _smlc.__version__

#: Status codes of step() (include/smlc/kernel/status.hpp), stable integers.
STATUS_OK = 0
STATUS_NON_FINITE_INPUT = 1
STATUS_SATURATED = 2

__all__ = ["ConfigError", "Problem", "SMLC", "PID", "LtiController", "RC", "AFC", "benchmark",
           "BenchmarkResult", "design_pid", "design_notch", "design_peak", "design_lead_lag",
           "design_lowpass", "StateSpace", "TransferFunction", "ss",
           "tf", "c2d", "sample_system", "pade", "pade_ss", "c2d_with_input_delay", "feedback",
           "series", "parallel", "frequency_response", "FrequencyResponse",
           "stability_margins", "StabilityMargins", "forced_response", "step_response",
           "impulse_response", "TimeResponse", "poles", "zeros", "dcgain", "STATUS_OK",
           "STATUS_NON_FINITE_INPUT", "STATUS_SATURATED", "run", "validate", "sweep",
           "analyze", "reproduce", "RunResult", "SweepResult", "ReproduceResult",
           "PAPER_SCENARIOS"]
