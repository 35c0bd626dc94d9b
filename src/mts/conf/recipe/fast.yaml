# @package _global_
# The fast recipe (README, "The fast recipe"), chosen by the input-size study and an epochs
# ladder: the fewest epochs at the smallest studied input size whose Series 1 and Series 2 both
# meet the Table 3 criteria. The lr drop comes halfway, as in the paper's 50-epoch recipe.
model:
  input_size: 128
train:
  epochs: 20
  lr_decay_epoch: 10
