# @package _global_
# The fast recipe (README, "The fast recipe"): the fastest setting whose Series 1 and Series 2
# both met the Table 3 criteria in an epochs ladder at the input-size study's smallest size
# (128 px; 20, 10, 5, 4 epochs met them, 3 missed Series 1's final-position criterion). The lr
# drops after half the epochs, as in the paper's 50-epoch recipe.
model:
  input_size: 128
train:
  epochs: 4
  lr_decay_epoch: 2
