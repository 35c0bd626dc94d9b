# The camera array flies free: every commanded pose is reached exactly (the paper's simulation).
_target_: mts.embodiment.FloatingCamera
