"""Tests of the notice of kernel compilation: one line when a brachio kernel compiles, a summary, silence otherwise."""

import io

import numba

from brachio.compile_notice import compile_notice


def _kernel(module: str):
    def add_one(x):
        return x + 1

    add_one.__module__ = module
    return numba.njit(add_one)  # no cache: it compiles at its first call


def test_a_compiled_brachio_kernel_is_announced_once_and_summed_up():
    """Two brachio kernels compiled in the block: one announcement, then 'compiled 2 kernels in ... s'."""
    stream = io.StringIO()
    first, second = _kernel("brachio.fake"), _kernel("brachio.controllers.fake")
    with compile_notice(stream) as listener:
        first(1)
        second(1.0)
    lines = stream.getvalue().splitlines()
    assert len(lines) == 2 and "compiling the numba kernels" in lines[0]
    assert lines[1].startswith("brachio: compiled 2 kernels in ") and listener.count == 2 and listener.seconds > 0


def test_nothing_is_said_when_nothing_of_brachio_compiles():
    """An already compiled kernel and another package's compilation print nothing."""
    mine, theirs = _kernel("brachio.fake"), _kernel("somebody.else")
    mine(1)
    stream = io.StringIO()
    with compile_notice(stream) as listener:
        mine(2)
        theirs(1)
    assert stream.getvalue() == "" and listener.count == 0
