"""The shortest closed loop (the yardstick): direct transcription over the self-motion manifolds."""

from repik.optimal.loop import OptimalResult, StartRecord, close_up, optimal_loop

__all__ = ["OptimalResult", "StartRecord", "close_up", "optimal_loop"]
