# Deep-3DMTS network: torchvision ResNet18, fc -> Linear(512, n_outputs), every layer fine-tuned.
n_outputs: 3            # (grad_x, grad_y, grad_z)
pretrained: auto        # auto | true | false (weights are never downloaded; see README)
weights_path: null      # a resnet18-f37072fd.pth file; null = the torch hub cache
input_size: 224         # images are resized to this and ImageNet-normalised
