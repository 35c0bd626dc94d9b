# A method whose factory is misspelt: refused in one line before any training.
_target_: mts.control.methods.array_metod
name: misspelt
label: Misspelt
grad_window: 5
