"""Arrays without reference counts for compiled hot loops (numba); generic, nothing here knows drilling.

Numba counts references on every array it passes to a function or slices: an out-of-line call to
``NRT_incref`` and ``NRT_decref`` each, with an atomic operation. In a loop that passes a dozen
arrays per right-hand side that is a large share of the time. Two remedies:

* :func:`borrowed` gives a view of the same data, shape and strides with a null meminfo, so those
  calls return at once. A borrowed view does not keep its array alive: whoever uses one keeps the
  owner alive until the last use, and calls :func:`keep_alive` on the owners there (numba frees an
  array after its last use, and a borrowed view does not count as one).
* :func:`without_refcounts` compiles a function that allocates no array without the counting at
  all, so not even the calls are made. Numba refuses, at compile time, an allocation in such a function.
"""

from __future__ import annotations

import numba as nb
from numba.extending import intrinsic

__all__ = ["borrowed", "keep_alive", "without_refcounts"]


@intrinsic
def borrowed(typingctx, array):
    """A view of ``array`` without its reference count (a null meminfo); it must not outlive the owner."""

    def codegen(context, builder, signature, args):
        source = context.make_array(signature.args[0])(context, builder, value=args[0])
        view = context.make_array(signature.return_type)(context, builder)
        context.populate_array(
            view, data=source.data, shape=source.shape, strides=source.strides, itemsize=source.itemsize, meminfo=None
        )
        return view._getvalue()

    return array(array), codegen


@nb.njit(cache=True, inline="never")
def keep_alive(*owners):
    """A last use of the arrays (or containers of arrays) that own borrowed views."""
    return len(owners)


def without_refcounts(function):
    """``numba.njit(cache=True)`` without reference counting (numba's ``_nrt=False``), for a function
    that creates no array (a slice or a view is fine): no ``NRT_incref``/``NRT_decref`` call for its
    array arguments and views. An allocation in it is a ``numba.TypingError`` when it compiles."""
    return nb.njit(cache=True, _nrt=False)(function)
