"""The names of DEG's normalizations (docs/design.md 7.1, 7.18, 7.25, 7.27): a leaf the CLI may import."""

DEG_BASES = ("union", "hw", "local")  # what the changed pixels are divided by
TOLERANT = "-tol"  # suffix: count only the changes no one-cell shift of an edge explains
WIDE = "-tol2"  # suffix: only the changes no shift of up to two cells explains (a noisy camera, 7.25)
MEDIAN = "-med"  # after WIDE: measured on heightmaps projected from median-filtered depth images (7.27)
DEG_NORMS = (
    *DEG_BASES,
    *(base + TOLERANT for base in DEG_BASES),
    *(base + WIDE for base in DEG_BASES),
    *(base + WIDE + MEDIAN for base in DEG_BASES),
)
DEFAULT_DEG_NORM = "local-tol"  # chosen by the validation of docs/design.md 7.18
