"""Safety: fault injection and the supervisor that brings the platform to a safe stop.

:class:`FaultInjector` corrupts a run's signals on the schedule of the scenario's
``faults``; :class:`SafetySupervisor` checks every step's joystick sample and scan and
answers with a :class:`Verdict` (the sanitised signals, brake or not, the fault named);
:func:`limit_increment` caps the speed near perceived obstacles; :class:`SafetyGuard`
executes a step's set point, or refuses it and brakes (the speed limit, the supervisor's
brake and the protective stop, in one place between the sequencer and the execution layer).
"""

from mpcshare.safety.faults import FAULT_KINDS, FaultInjector, FaultKind
from mpcshare.safety.guard import GuardOutput, SafetyGuard
from mpcshare.safety.params import SafetyParams
from mpcshare.safety.supervisor import (
    SUPERVISOR_FAULTS,
    SafetySupervisor,
    Verdict,
    blocked_scan,
    limit_increment,
)

__all__ = [
    "FAULT_KINDS",
    "FaultInjector",
    "FaultKind",
    "GuardOutput",
    "SUPERVISOR_FAULTS",
    "SafetyGuard",
    "SafetyParams",
    "SafetySupervisor",
    "Verdict",
    "blocked_scan",
    "limit_increment",
]
