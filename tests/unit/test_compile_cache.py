"""numba's disk caches are dropped when any kernel source changes (footwell/numerics/compile.py).

numba checks a cached function against its own file only, so an edit to a helper inlined from
another module (the muscle curves inside the state derivative) left the old code running; this
was seen while building the zero-length floor. Exercised on a copy of the package layout.
"""

from footwell.numerics import compile as C


def _tree(root):
    for d in C._KERNEL_DIRS:
        (root / d / "__pycache__").mkdir(parents=True)
        (root / d / "mod.py").write_text(f"# {d}\n")
        (root / d / "__pycache__" / "mod.f-1.py311.nbi").write_bytes(b"index")
        (root / d / "__pycache__" / "mod.f-1.py311.1.nbc").write_bytes(b"code")


def test_an_edit_to_any_kernel_module_drops_every_cache(tmp_path, monkeypatch):
    from numba.core import config

    _tree(tmp_path)
    monkeypatch.setattr(C, "_PACKAGE", tmp_path)
    monkeypatch.setattr(config, "CACHE_DIR", "")  # numba's in-tree caches, whatever NUMBA_CACHE_DIR the run has
    C._drop_stale_caches()  # no stamp yet: caches of unknown provenance are dropped
    assert not list(tmp_path.glob("*/__pycache__/*.nb?"))
    (tmp_path / "numerics" / "__pycache__" / "mod.f-1.py311.nbi").write_bytes(b"index")
    C._drop_stale_caches()  # nothing changed: kept
    assert list(tmp_path.glob("numerics/__pycache__/*.nbi"))
    (tmp_path / "physics" / "mod.py").write_text("# physics, edited\n")
    C._drop_stale_caches()
    assert not list(tmp_path.glob("*/__pycache__/*.nb?"))


def test_with_numba_cache_dir_the_caches_there_are_dropped_too(tmp_path, monkeypatch):
    """With NUMBA_CACHE_DIR set numba keeps the caches in a folder of its own per source
    directory (numba.core.caching, _UserProvidedCacheLocator), not in __pycache__: an edit to an
    inlined helper's module left the state derivative's old code there (seen in session 21,
    timing a contact-loop variant with its own NUMBA_CACHE_DIR)."""
    from numba.core import config
    from numba.core.caching import _CacheLocator

    package, cache_dir = tmp_path / "pkg", tmp_path / "numba_cache"
    _tree(package)
    monkeypatch.setattr(C, "_PACKAGE", package)
    monkeypatch.setattr(config, "CACHE_DIR", str(cache_dir))
    folders = [cache_dir / _CacheLocator.get_suitable_cache_subpath(str(package / d / "mod.py")) for d in C._KERNEL_DIRS]
    for f in folders:
        f.mkdir(parents=True)
        (f / "mod.f-1.py311.nbi").write_bytes(b"index")
    C._drop_stale_caches()  # no stamp yet
    assert not list(cache_dir.glob("*/*.nb?"))
    (folders[0] / "mod.f-1.py311.nbi").write_bytes(b"index")
    C._drop_stale_caches()  # nothing changed: kept
    assert list(cache_dir.glob("*/*.nbi"))
    (package / "physics" / "mod.py").write_text("# physics, edited\n")
    C._drop_stale_caches()
    assert not list(cache_dir.glob("*/*.nb?"))
    assert list(package.glob("*/__pycache__/*.nb?")), "the in-tree caches are not numba's while NUMBA_CACHE_DIR is set"


def test_a_numba_without_its_cache_locator_helper_still_imports(tmp_path, monkeypatch):
    """_cache_folders uses a private numba helper; without it, the in-tree folders are used."""
    from numba.core import caching, config

    monkeypatch.setattr(C, "_PACKAGE", tmp_path)
    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path / "numba_cache"))
    monkeypatch.delattr(caching._CacheLocator, "get_suitable_cache_subpath")
    assert C._cache_folders() == [tmp_path / d / "__pycache__" for d in C._KERNEL_DIRS]
