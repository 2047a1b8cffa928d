"""The engine's versions, each for one purpose.

* :data:`ENGINE_REVISION` — the numbers: bumped by hand when a change of the engine changes the
  numbers a run produces or the variables a run file holds.  It names runs in a campaign's
  cache (:func:`ngf.campaign.cache.run_hash`) and keys checkpoints (:mod:`ngf.dem.checkpoint`):
  a run resumed from a checkpoint of another revision would join two engines in one file.
* :data:`CHECKPOINT_FORMAT` — the layout of a checkpoint's named fields (``Simulation.fields``,
  ``RunRecorder.fields``); bumped when a field is added, removed or changes meaning, with a
  reader for the format before in :mod:`ngf.dem.checkpoint`.
* the kernel-source hash (:func:`ngf._kernel_cache.kernel_tag`) — the compiled code: it names
  numba's cache folder, so that a kernel never runs with callees compiled from other sources.
  It changes with every edit of a kernel file, comments included, so it keys nothing else.

The package version is recorded in every output file; it keys neither runs nor checkpoints
(a release that leaves the engine alone keeps both valid, and an edit between releases that
changes the numbers bumps ENGINE_REVISION).
"""

#: 4: the kinetic stress profiles; 5: the transient's blocks, the displacement flow, records on
#: the snapshot lattice, the stationarity test
ENGINE_REVISION = 5

#: 1: the pickled Simulation and RunRecorder (ngf ≤ 22 Dec 2026); 2: named fields (npz + JSON)
CHECKPOINT_FORMAT = 2
