cache_dir: outputs/cache   # datasets and trained models, keyed by fingerprint
