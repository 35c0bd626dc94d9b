"""Small utilities every layer may use: atomic files, cache entries, CPUs and process pools, errors."""
