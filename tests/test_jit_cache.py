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


# -- kernels are compiled without numba's reference counting -------------------------------
import numpy as np  # noqa: E402
import pytest  # noqa: E402

jit_disabled = pytest.mark.skipif(numba.config.DISABLE_JIT, reason="needs the compiler")


@jit_disabled
def test_a_kernel_that_allocates_without_saying_so_fails_to_compile():
    @_jit.njit(cache=False)
    def sums_a_new_array(n):
        a = np.zeros(n)
        a[0] = 1.0
        return a.sum()

    # without the runtime numba cannot type the allocation: a compile error, never a leak
    with pytest.raises(numba.core.errors.TypingError):
        sums_a_new_array(3)


def test_a_kernel_that_says_it_allocates_can():
    @_jit.njit(cache=False, allocates=True)
    def makes_an_array(n):
        a = np.zeros(n)
        a[1] = 2.0
        return a

    assert makes_an_array(3).tolist() == [0.0, 2.0, 0.0]


def test_kernels_without_reference_counting_read_and_write_their_callers_arrays():
    @_jit.njit(cache=False)
    def scale_rows(m, f):
        for i in range(m.shape[0]):
            row = m[i]  # a view: no reference count is taken, the caller owns m
            for j in range(row.shape[0]):
                row[j] *= f[i]

    m = np.ones((3, 2))
    scale_rows(m, np.array([1.0, 2.0, 3.0]))
    assert m.tolist() == [[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]
