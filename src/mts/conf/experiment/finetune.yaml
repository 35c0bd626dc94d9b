# @package _global_
# Fine-tune the ResNet18 gradient regressor with Table 2's selected values (paper section 3.2)
# and draw Fig. 3. Generates or reuses the dataset; the trained model is cached too.
defaults:
  - override /runner: finetune
