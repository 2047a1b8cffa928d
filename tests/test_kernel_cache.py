"""The numba cache folder follows the kernel sources (a stale cross-module cache cannot be reused)."""
import os
import shutil

from numba.core.registry import CPUDispatcher

import ngf._kernel_cache as kc
from ngf.dem import blocks, contact, integrators, neighbors, pairs, state, walls
from ngf.dem.cells import annular
from ngf.measure import profiles


def test_every_kernel_caches_in_the_folder_of_its_source_version():
    folder = kc.cache_dir()
    assert os.path.basename(folder) == f"kernels-{kc.kernel_tag()}"
    n = 0
    for mod in (blocks, contact, integrators, neighbors, pairs, state, walls, annular, profiles):
        for obj in vars(mod).values():
            if isinstance(obj, CPUDispatcher) and obj.__module__ == mod.__name__:
                assert obj._cache._impl.locator._cache_path.startswith(folder), obj
                n += 1
    assert n > 30
    import numba

    assert numba.config.CACHE_DIR != folder          # the setting is restored after the imports


def test_tag_changes_with_any_kernel_source(tmp_path):
    for sub in kc.KERNEL_PACKAGES:
        shutil.copytree(kc.PACKAGE / sub, tmp_path / sub, ignore=shutil.ignore_patterns("__pycache__"))
    for name in kc.KERNEL_MODULES:
        shutil.copy(kc.PACKAGE / name, tmp_path / name)
    tag = kc.kernel_tag(tmp_path)
    assert tag == kc.kernel_tag()
    for name in ("measure/profiles.py", "periodic.py"):   # a package's module, a shared one
        f = tmp_path / name
        f.write_text(f.read_text() + "\n# an edit\n")
        assert kc.kernel_tag(tmp_path) != tag
        tag = kc.kernel_tag(tmp_path)


def test_old_source_versions_are_pruned(tmp_path):
    import time

    for i in range(6):
        (tmp_path / f"kernels-{i:016d}").mkdir()
        t = time.time() - 100 + i
        os.utime(tmp_path / f"kernels-{i:016d}", (t, t))
    kc._prune(str(tmp_path), "kernels-new")
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == [f"kernels-{i:016d}" for i in (3, 4, 5)]      # with the new one: KEEP = 4
