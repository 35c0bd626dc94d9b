# The series of paper_series, each as its own command line would run it, and report.md.
_target_: mts.experiments.paper.PaperRunner
