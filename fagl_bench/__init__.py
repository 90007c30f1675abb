"""fagl-bench: a benchmark for fine-grained antipodal grasp learning in clutter."""

__version__ = "0.5.0"
