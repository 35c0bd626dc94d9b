# @package _global_
# The paper's fine-tuning recipe (the default): 224 px input, 50 epochs, lr x 0.01 after epoch 25.
# Its values are those of conf/model/resnet18.yaml and conf/train/paper.yaml, so this file adds
# nothing; `recipe=fast` sets the few values the fast recipe changes.
