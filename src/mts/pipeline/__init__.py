"""The pipeline stages (dataset, trained model, evaluation) and the records they write."""
