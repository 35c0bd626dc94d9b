"""`python -m mts.pipeline.training_job JOB.json`: one training in this (child) process."""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

from mts.config.schema import read_config
from mts.core.errors import UserError, user_error_of
from mts.pipeline.training_run import train_model


def main(job_file: str) -> int:
    logging.basicConfig(level=logging.INFO, format="[%(asctime)s][%(name)s][%(levelname)s] - %(message)s")
    job = json.loads(Path(job_file).read_text())
    try:
        try:
            train_model(read_config(job["cfg"]),  # the parent validated it
                        Path(job["dataset_dir"]), job["dataset_key"],
                        Path(job["weights"]) if job["weights"] else None, job["precision"], Path(job["work"]),
                        job["threads"])
        except OSError as err:
            raise (user_error_of(err) or err) from None
    except UserError as err:  # the parent reports it, in one line
        Path(job_file).with_suffix(".error").write_text(str(err))
        return err.exit_code
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
