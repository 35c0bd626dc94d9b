# 3D Move To See (paper section 2, reference doc): segment the fruit in each of the nine array
# views and fit the direction gradient by least squares.
_target_: mts.control.methods.array_method
name: 3dmts
label: 3DMTS
# N of the stop rule's running mean. The training data is recorded by this same servo, so its
# window stays in the controller group, which the dataset's cache key covers.
grad_window: ${controller.grad_window}
