"""The paper's published numbers and the thresholds we judge our results by, in one place."""

from __future__ import annotations

# Fig. 3: final per-element MSE of the fine-tuning.
FINAL_TRAIN_MSE = 0.552
FINAL_VAL_MSE = 1.896

# Section 3.1: the training data, 55 trajectories of 30 samples split 70:30 (training, validation).
PAPER_SPLIT = (1155, 495)

# Table 2: the selected hyperparameters and the losses they reached.
TABLE2_SELECTED = {"epochs": 50, "batch_size": 64, "lr": 1e-5, "jitter_px": 0,
                   "train_mse": FINAL_TRAIN_MSE, "val_mse": FINAL_VAL_MSE}

# Table 3, in the column order of mts.analysis.table3.COLUMNS: Deep-3DMTS steps, steps delta to
# the baseline, final position delta [mm], start size [%], Deep-3DMTS final size [%], size delta [pp].
TABLE3 = {
    "series1": {
        "mean": (33.4, -3.7, 11.1, 1.75, 30.59, 1.39), "max": (41, 5, 28.7, 3.13, 35.46, 5.01),
        "min": (23, -12, 1.8, 0.64, 28.76, 0.10), "Ex 1": (41, -3, 6.3, 2.87, 30.94, 1.62),
        "Ex 2": (33, -1, 1.8, 1.57, 30.65, 1.18), "Ex 3": (32, -1, 19.5, 1.80, 31.71, 2.16),
        "Ex 4": (23, -12, 10.5, 0.74, 30.53, 1.30),
    },
    "series2": {
        "mean": (31.4, -4.8, 11.4, 1.69, 30.19, 1.65), "max": (41, 6, 19.5, 3.42, 31.79, 2.82),
        "min": (20, -19, 3.4, 0.81, 28.81, 0.38),
    },
}



def has_examples(series: str) -> bool:
    """Whether the paper reports example trials for the series (Table 3's Ex rows, Fig. 4)."""
    return any(row.startswith("Ex ") for row in TABLE3[series])


# Series 2: final over start fruit size, ratio of the means (Deep-3DMTS, baseline).
SERIES2_GROWTH = (17.8, 16.8)

# A trial ends with the fruit unoccluded when at most this fraction of it is hidden.
UNOCCLUDED_FINAL = 0.05
# A view is clear once at most this share of the fruit is hidden: the steps until the view first
# clears (trial_measures.csv) count to there. Ours, not the paper's.
CLEAR_OCCLUSION = 0.10

# Our acceptance criteria for a Table 3 series of 12 trials (Deep-3DMTS against the baseline on
# the same scenes): (name, threshold, direction). Judged by mts.analysis.table3.table3_criteria.
TABLE3_CRITERIA = (
    ("clear trials (final occlusion <= 5 %) per 12", 11, ">="),
    ("mean final-position delta to the baseline [mm]", 20.0, "<="),
    ("mean size delta to the baseline [pp]", 3.0, "<="),
    ("mean final size [% image]", 25.0, ">="),
    ("growth, mean final over mean start size", 10.0, ">="),
)
