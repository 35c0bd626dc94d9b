"""The one list of which config values make a cached entry's content: a dataset's key covers
every value of DATASET_GROUPS and DATASET_KEYS (the controller's as the data's servo has them:
w1 = 1 and w2 = 0 always, mts.config.setting.data_setting), a model's every value of MODEL_GROUPS and its
dataset's key, and nothing else (less what they name in NOT_CONTENT, values that say how or
where a thing is built or found, not what it holds). Every other group (trials, evaluation,
bench, soak, paths, executor, ...) changes no cached bytes. tests/test_content_keys.py changes
a value in every group and checks that the keys follow this list."""

from __future__ import annotations

DATASET_GROUPS = ("scene", "camera", "renderer", "segmentation", "controller", "dataset")
DATASET_KEYS = ("trials.min_occlusion", "trials.max_occlusion")  # which scenes are eligible
MODEL_GROUPS = ("model", "train", "trainer", "callbacks", "logger")
NOT_CONTENT = (
    "dataset.workers",  # any number of workers gives the same bytes
    "train.dataset_dir",  # a given folder enters by its identity (its key and digest), not its path
    "model.weights_path",  # the ImageNet weights enter by their identity (their digest), not their path
)


def content_of(values: dict, group: str) -> dict:
    """A group's values as its entry's key covers them (NOT_CONTENT left out)."""
    dropped = {key.split(".", 1)[1] for key in NOT_CONTENT if key.startswith(f"{group}.")}
    return {k: v for k, v in values.items() if k not in dropped}
