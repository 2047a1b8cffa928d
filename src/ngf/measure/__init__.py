"""Coarse-graining of grain data into fields (paper Appendix, SPEC §6).

Functions take plain arrays (positions, velocities, radii, the contact list
with its forces), so the run loop calls them on the live state and the same
functions work offline on saved configurations.
"""
from ngf._kernel_cache import kernel_cache

with kernel_cache():        # the coarse-graining kernels (see ngf._kernel_cache)
    from ngf.measure.cg import ANNULAR, GEOMETRIES, PLANAR  # noqa: F401
    from ngf.measure.profiles import grain_stress  # noqa: F401
    from ngf.measure.bulk import planar_bulk  # noqa: F401
    from ngf.measure.radial import annular_summary, radial_profiles  # noqa: F401
