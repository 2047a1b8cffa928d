"""Coarse-graining of grain data into fields (paper Appendix, SPEC §6), and the
measurements of a run file.

The coarse-graining (:mod:`ngf.measure.cg`, :mod:`ngf.measure.profiles`) takes plain arrays
(positions, velocities, radii, the contact list with its forces), so the run loop calls it
on the live state and the same functions work offline on saved configurations.  The
measurements of a run (:mod:`~ngf.measure.bulk`, :mod:`~ngf.measure.radial`,
:mod:`~ngf.measure.gap`, :mod:`~ngf.measure.blocks`, :mod:`~ngf.measure.stationarity`,
:mod:`~ngf.measure.summaries`) take the run's Dataset (a run file, or what the recorder
builds) and read its variables and attributes by name (``block_*``, ``v_x``, ``cell_kind``,
``cell_R``, ...); :mod:`~ngf.measure.windows` takes arrays again.  Nothing here imports
:mod:`ngf.dem`.
"""
from ngf._kernel_cache import kernel_cache

with kernel_cache():        # the coarse-graining kernels (see ngf._kernel_cache)
    from ngf.measure.cg import ANNULAR, GEOMETRIES, PLANAR  # noqa: F401
    from ngf.measure.profiles import grain_stress  # noqa: F401
    from ngf.measure.bulk import planar_bulk  # noqa: F401
    from ngf.measure.radial import annular_summary, radial_profiles  # noqa: F401
