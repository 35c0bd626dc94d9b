"""The fault campaign as a (slow) test: 20 SIGKILLs, and a Ctrl-C and a SIGTERM per stage, each rerun identical."""

import pytest

from fault_campaign import main

pytestmark = pytest.mark.slow


def test_every_kill_point_reruns_to_the_uninterrupted_bytes(tmp_path):
    assert main(["--kills", "20", "--seed", "0", "--work", str(tmp_path)]) == 0
