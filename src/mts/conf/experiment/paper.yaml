# @package _global_
# Everything the paper reports: Fig. 3 (fine-tuning), Table 3 Series 1 (Fig. 4) and Series 2
# (Figs. 5-6), and report.md putting each beside the paper's numbers. Each series runs as its
# own experiment file says, in a sub-folder; command-line overrides apply to both.
defaults:
  - override /runner: paper
  - override /dataset: beyond_best_view   # as its series have it (README, deviations)
paper_series: [table3_series1, table3_series2]
