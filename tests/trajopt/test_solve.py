"""Solving a prepared NLP: a Ctrl-C that CasADi swallows during IPOPT is raised again."""

from __future__ import annotations

import signal

import pytest

from trajopt.solve import interrupt_reraised


@pytest.fixture(autouse=True)
def default_sigint_handler():
    """Python's own Ctrl-C handler, as in a terminal (pytest-xdist's workers replace it)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_a_swallowed_ctrl_c_is_raised_after_the_block() -> None:
    """CasADi catches the KeyboardInterrupt of a Ctrl-C between IPOPT iterations and
    returns a failed solve; the block re-raises it once the solver returns."""
    swallowed = []
    with pytest.raises(KeyboardInterrupt), interrupt_reraised():
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:  # as CasADi does
            swallowed.append(True)
    assert swallowed == [True]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_an_error_after_a_ctrl_c_is_reported_as_the_interrupt() -> None:
    with pytest.raises(KeyboardInterrupt) as caught, interrupt_reraised():
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            raise RuntimeError("KeyboardInterruptException") from None
    assert isinstance(caught.value.__cause__, RuntimeError)


def test_without_ctrl_c_the_block_passes_through() -> None:
    with interrupt_reraised():
        value = 1
    assert value == 1
    with pytest.raises(ValueError, match="other"), interrupt_reraised():
        raise ValueError("other")
