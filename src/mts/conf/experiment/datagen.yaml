# @package _global_
# Generate (or reuse from the cache) the paper's training data, section 3.1.
# Writes the dataset under ${paths.cache_dir}/datasets/<fingerprint>/ and a preview figure.
defaults:
  - override /runner: datagen
