from mts.control.stopping import FRUIT_LOST, GRADIENT_CONVERGED, SIZE_REACHED, STEP_CAP, StopRule


def test_running_mean_needs_a_full_window():
    rule = StopRule(grad_stop=1.5, window=3, size_stop=0.4, max_steps=125)
    assert rule.update(0, 0.1, 0.1) is None  # one small gradient alone does not stop
    assert rule.update(1, 0.1, 0.2) is None  # window not full yet
    assert rule.update(2, 0.1, 4.5) is None  # mean (0.1 + 0.2 + 4.5) / 3 = 1.6
    assert rule.update(3, 0.1, 3.0) is None  # mean (0.2 + 4.5 + 3.0) / 3 = 2.57
    assert rule.update(4, 0.1, 0.3) is None  # mean 2.6
    assert rule.update(5, 0.1, 0.3) == GRADIENT_CONVERGED  # mean (3.0 + 0.3 + 0.3) / 3 = 1.2


def test_size_lost_and_cap():
    assert StopRule(1.5, 5, 0.4, 125).update(0, 0.41, 30.0) == SIZE_REACHED
    assert StopRule(1.5, 5, 0.4, 125).update(3, 0.0, None) == FRUIT_LOST
    rule = StopRule(1.5, 5, 0.4, max_steps=2)
    assert [rule.update(s, 0.1, 20.0) for s in range(3)] == [None, None, STEP_CAP]
