"""Hydra composes every experiment: the paper's series with the user's overrides, the Trainer,
its callbacks and loggers from config groups, and the CPU share of a parallel sweep's jobs."""

import json
import os

from omegaconf import OmegaConf

from conftest import EXAMPLES, TINY_DATA, TINY_TRAIN, compose_config, compose_raw
from mts.cli.sweep_jobs import parallel_jobs
from mts.experiments.runner import checked_run
from mts.core.conf_files import config_folders
from mts.config.schema import validate_config
from mts.experiments.paper import series_configs


def test_paper_series_take_group_overrides_and_deletions():
    overrides = ["+experiment=paper", "renderer=egl", "trials.n_trials=3", "evaluation.examples=[0,1,2]",
                 "~callbacks.last_checkpoint"]
    configs = series_configs(["table3_series1", "table3_series2"], overrides)
    assert list(configs) == ["table3_series1", "table3_series2"]
    for name, cfg in configs.items():
        root = validate_config(cfg)
        assert root.renderer.backend.endswith("EglRenderer") and root.trials.n_trials == 3, name
        assert list(root.callbacks) == ["best_checkpoint"], name
    s1, s2 = (validate_config(c) for c in configs.values())
    assert s1.evaluation.series == "series1" and s2.evaluation.start_offset == [-0.05, 0.05]
    assert (s1.trials.seed, s2.trials.seed) == (1000, 2000)  # each series' own file still applies


def _differences(a: dict, b: dict, prefix: str = "") -> set[str]:
    keys = set(a) | set(b)
    out = set()
    for key in keys:
        if isinstance(a.get(key), dict) and isinstance(b.get(key), dict):
            out |= _differences(a[key], b[key], f"{prefix}{key}.")
        elif a.get(key) != b.get(key):
            out.add(f"{prefix}{key}")
    return out


def test_the_fast_recipe_changes_only_input_size_epochs_and_lr_drop():
    paper = OmegaConf.to_container(compose_raw(["+experiment=table3_series2"]), resolve=True)
    assert paper == OmegaConf.to_container(compose_raw(["+experiment=table3_series2", "recipe=paper"]), resolve=True)
    fast = OmegaConf.to_container(compose_raw(["+experiment=table3_series2", "recipe=fast"]), resolve=True)
    assert _differences(paper, fast) == {"model.input_size", "train.epochs", "train.lr_decay_epoch",
                                         "trainer.max_epochs"}  # max_epochs follows train.epochs
    assert (paper["model"]["input_size"], paper["train"]["epochs"], paper["train"]["lr_decay_epoch"]) == (224, 50, 25)
    assert fast["train"]["lr_decay_epoch"] * 2 == fast["train"]["epochs"]  # the drop halfway, as in the paper
    smoke = validate_config(compose_raw(["+experiment=smoke", "recipe=fast"]))
    assert (smoke.model.input_size, smoke.train.epochs) == (64, 1)  # an experiment's own values win
    study = validate_config(compose_raw(["+experiment=study_training_set"]))
    assert (study.model.input_size, study.train.epochs) == (fast["model"]["input_size"], fast["train"]["epochs"])


def test_trainer_callbacks_and_logger_come_from_their_groups():
    cfg = compose_config(["+experiment=finetune", "trainer.log_every_n_steps=5", "logger=tensorboard"])
    assert cfg.trainer["_target_"] == "lightning.pytorch.Trainer" and cfg.trainer["log_every_n_steps"] == 5
    assert cfg.trainer["max_epochs"] == cfg.train.epochs == 50  # interpolated from the recipe
    assert sorted(cfg.logger) == ["csv", "tensorboard"]
    assert {n["_target_"].rsplit(".", 1)[1] for n in cfg.callbacks.values()} == {"ModelCheckpoint"}


def test_tensorboard_logger_writes_an_offline_log(tiny_dataset, tmp_path):
    from mts.pipeline.training import ensure_model

    cfg = compose_config([*TINY_DATA, *TINY_TRAIN, "+experiment=finetune", "logger=tensorboard",
                          f"train.dataset_dir={tiny_dataset}", f"paths.cache_dir={tmp_path}"])
    model, _ = ensure_model(cfg)
    assert list((model / "tensorboard").glob("events.out.tfevents.*"))
    assert (model / "csv" / "metrics.csv").is_file()
    assert "tensorboard" in " ".join(json.loads((model / "manifest.json").read_text())["files"])


def test_parallel_joblib_jobs_divide_the_cpus():
    joblib = OmegaConf.create({"_target_": "hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher",
                               "n_jobs": 2})
    assert parallel_jobs(joblib) == 2
    basic = OmegaConf.create({"_target_": "hydra._internal.core_plugins.basic_launcher.BasicLauncher"})
    assert parallel_jobs(basic) == 1


def test_the_cluster_launcher_examples_compose():
    from hydra import compose, initialize_config_dir

    from mts.core.conf_files import CONF_DIR

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        slurm = compose(config_name="config", overrides=["+experiment=smoke", "hydra/launcher=slurm",
                                                         "hydra.launcher.partition=cpu"], return_hydra_config=True)
        ray = compose(config_name="config", overrides=["+experiment=smoke", "hydra/launcher=ray_cluster",
                                                       "hydra.launcher.address=head:6379"], return_hydra_config=True)
    assert slurm.hydra.launcher._target_.endswith("SlurmLauncher") and slurm.hydra.launcher.partition == "cpu"
    assert slurm.hydra.launcher.max_num_timeout == 3 and slurm.hydra.launcher.cpus_per_task == 8
    assert ray.hydra.launcher._target_.endswith("RayLauncher") and ray.hydra.launcher.address == "head:6379"
    assert ray.hydra.launcher.cpus_per_job == 2


def test_a_config_dir_is_composed_with_in_either_form(tmp_path):
    """`--config-dir DIR` and `--config-dir=DIR` both add the user's folder: its scene composes,
    an unknown one is one line listing it beside the shipped ones."""
    import shutil

    from command_line import run_command_line
    from mts.cli.app import config_dirs

    folder = str(EXAMPLES / "conf")
    odd = tmp_path / "my conf, 'copy'"  # a folder name Hydra's grammar must see quoted
    shutil.copytree(folder, odd)
    for given in (["--config-dir", folder], [f"--config-dir={folder}"], ["-cd", folder], ["--config-dir", str(odd)]):
        assert config_dirs([*given, "scene=lone_fruit"]) == [given[-1].removeprefix("--config-dir=")]
        shown = run_command_line(tmp_path, [*given, "scene=lone_fruit", "+experiment=scene_preview", "--cfg", "job"])
        assert shown.returncode == 0 and "lone_fruit.LoneFruit" in shown.stdout, shown.stderr[-2000:]
        refused = run_command_line(tmp_path, [*given, "scene=nope"])
        err = refused.stderr.strip().splitlines()
        assert refused.returncode == 2 and len(err) == 1 and "lone_fruit" in err[0] and "table1" in err[0], err


def test_the_files_a_bench_or_the_paper_names_may_be_a_users(tmp_path):
    """bench.scenes, bench.recipes, bench.executors and paper_series name config files the way a
    group override does: a user's folder on the search path counts, checked by the command line
    before the run and by the run itself (inside Hydra, where the config has no hydra node)."""
    import shutil

    import pytest
    from hydra import compose, initialize_config_dir
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import OmegaConf

    from mts.core.conf_files import CONF_DIR
    from mts.config.schema import ConfigError, validate_config
    from mts.experiments.record import search_path_of

    user = tmp_path / "conf"
    shutil.copytree(EXAMPLES / "conf", user)
    for group, name in (("recipe", "fast"), ("executor", "local"), ("experiment", "table3_series2")):
        (user / group).mkdir(exist_ok=True)
        shutil.copy(CONF_DIR / group / f"{name}.yaml", user / group / f"my_{name}.yaml")
    mine = ["runner=bench", "bench.scenes=[lone_fruit]", "bench.recipes=[my_fast]", "bench.executors=[my_local]",
            "paper_series=[my_table3_series2]"]
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose(config_name="config", overrides=[f"hydra.searchpath=[file://{user}]", *mine],
                      return_hydra_config=True)
        validate_config(cfg)  # the command line's check: the sources are in the config's hydra node
        without_hydra = OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"])
        with pytest.raises(ConfigError, match="bench.recipes='my_fast'"):
            validate_config(without_hydra)  # outside a run: the shipped files only
        before = HydraConfig.instance().cfg
        with search_path_of([user]):  # as inside the run Hydra started
            validate_config(without_hydra)
        assert HydraConfig.instance().cfg is before  # put back as it was
        # The paper composes each series to check its runner: the user's series composes there too.
        paper = compose(config_name="config", overrides=[f"hydra.searchpath=[file://{user}]", "runner=paper",
                                                         "paper_series=[my_table3_series2]"], return_hydra_config=True)
        assert checked_run(paper, config_folders(paper))[0].paper_series == ["my_table3_series2"]


def test_a_users_experiment_runs_through_the_command_line_with_its_own_runner(tmp_path):
    """examples/occlusion_census.py: one YAML file and one Runner class, no edit in mts."""
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(EXAMPLES), os.environ.get("PYTHONPATH", "")])}
    base = [sys.executable, "-m", "mts.experiments", "--config-dir", str(EXAMPLES / "conf"),
            "+experiment=occlusion_census", "trials.n_trials=3", "camera.image_size=64"]
    result = subprocess.run([*base, f"hydra.run.dir={tmp_path / 'run'}"], cwd=tmp_path, capture_output=True,
                            text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    census = json.loads((tmp_path / "run" / "census.json").read_text())
    assert len(census["scenes"]) == 3 and sum(census["histogram"]) == 3 and len(census["histogram"]) == 5
    assert all(0 < s["start_occlusion"] < 1 for s in census["scenes"])
    recorded = OmegaConf.load(tmp_path / "run" / ".hydra" / "config.yaml")
    assert recorded.runner == {"_target_": "occlusion_census.OcclusionCensus", "bins": 5}
    refused = subprocess.run([*base, "runner.bins=0", f"hydra.run.dir={tmp_path / 'bad'}"], cwd=tmp_path,
                             capture_output=True, text=True, env=env, timeout=300)
    lines = refused.stderr.strip().splitlines()
    assert refused.returncode == 2 and len(lines) == 1 and "runner.bins" in lines[0], lines
    assert not (tmp_path / "bad").exists()
