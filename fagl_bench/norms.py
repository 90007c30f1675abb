"""The names of DEG's normalizations (docs/design.md#deg-normalization): a leaf the CLI may import."""

DEG_BASES = ("union", "hw", "local")  # what the changed pixels are divided by
TOLERANT = "-tol"  # suffix: count only the changes no one-cell shift of an edge explains
WIDE = "-tol2"  # suffix: only the changes no shift of up to two cells explains (docs/design.md#deg-under-noise)
MEDIAN = "-med"  # after WIDE: on heightmaps projected from median-filtered depth (docs/design.md#median-filtered-deg)
DEG_NORMS = (
    *DEG_BASES,
    *(base + TOLERANT for base in DEG_BASES),
    *(base + WIDE for base in DEG_BASES),
    *(base + WIDE + MEDIAN for base in DEG_BASES),
)
DEFAULT_DEG_NORM = "local-tol"  # chosen by the validation of docs/design.md#deg-validation
