"""The four termination rules of 3DMTS (paper section 4, reference doc "Termination")."""

from __future__ import annotations

from collections import deque

from mts.embodiment import JOINT_LIMIT, UNREACHABLE

FRUIT_LOST = "fruit_lost"
SIZE_REACHED = "size_reached"
GRADIENT_CONVERGED = "gradient_converged"
STEP_CAP = "step_cap"
STOP_REASONS = (GRADIENT_CONVERGED, SIZE_REACHED, FRUIT_LOST, STEP_CAP, UNREACHABLE, JOINT_LIMIT)
# Decided after the episode from the simulator, over whichever rule stopped it: the region the
# servo took for the target at its final view is mostly another body (a neighbouring fruit).
WRONG_FRUIT = "wrong_fruit"


class StopRule:
    """Feed it every step's fruit size and gradient norm; it says when and why to stop."""

    def __init__(self, grad_stop: float, window: int, size_stop: float, max_steps: int) -> None:
        self.grad_stop = grad_stop
        self.size_stop = size_stop
        self.max_steps = max_steps
        self._norms: deque[float] = deque(maxlen=window)

    def update(self, step: int, fruit_size: float, grad_norm: float | None) -> str | None:
        if grad_norm is None:
            return FRUIT_LOST
        self._norms.append(grad_norm)
        if fruit_size >= self.size_stop:
            return SIZE_REACHED
        if len(self._norms) == self._norms.maxlen and sum(self._norms) / len(self._norms) < self.grad_stop:
            return GRADIENT_CONVERGED
        if step >= self.max_steps:
            return STEP_CAP
        return None
