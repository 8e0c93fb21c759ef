"""The compiled-code cache is keyed by the kernel sources, and stale folders are pruned."""

from __future__ import annotations

import os
import time

import numba

from evdiff import _jit


def test_cache_folder_is_named_after_the_kernel_sources():
    assert numba.config.CACHE_DIR.endswith(_jit._fingerprint())


def test_stale_sibling_folders_are_removed(tmp_path):
    root = tmp_path / "numba"
    old, recent, current = root / "aaaa", root / "bbbb", root / "cccc"
    for d in (old, recent):
        d.mkdir(parents=True)
    past = time.time() - _jit._STALE_S - 10
    os.utime(old, (past, past))
    _jit._prune_stale(current)
    assert current.is_dir() and recent.is_dir() and not old.exists()


def test_a_users_numba_cache_keeps_its_other_folders(tmp_path):
    user = tmp_path / "numba"
    theirs, ours_old = user / "someproject", user / "evdiff-aaaa"
    for d in (theirs, ours_old):
        d.mkdir(parents=True)
        past = time.time() - _jit._STALE_S - 10
        os.utime(d, (past, past))
    _jit._prune_stale(user / "evdiff-bbbb")
    assert theirs.is_dir() and not ours_old.exists()
