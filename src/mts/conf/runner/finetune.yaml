# The ResNet18 fine-tuned on the training data (or taken from the cache): Table 2's runs.
_target_: mts.experiments.finetune.FinetuneRunner
