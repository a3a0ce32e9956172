"""The model checker: explore nets, decide properties, explain the answers.

Every answer is a :class:`Result` with a three-valued :class:`Verdict`; a violated property
carries the shortest witness :class:`Trace`.
"""

from petriflow.check._result import Result, Stats, Trace, Verdict

__all__ = ["Result", "Stats", "Trace", "Verdict"]
