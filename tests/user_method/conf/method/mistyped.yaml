# 3DMTS's noise floor with a misspelt key: refused in one line before anything runs.
_target_: mts.control.methods.array_method
name: mistyped
label: Mistyped
grad_window: 5
start_shfit: 0.001
