"""The compile notice (vbgen.jitnotice): said once when numba compiles for long, with how
many kernels took how long at the end; nothing when nothing long is compiled."""

from __future__ import annotations

import io

import numba
import pytest

from vbgen import cli, jitnotice


def _new_kernel(k: int):
    """A kernel that calls another, both new to numba (no cache): two compilations, nested."""
    inner = numba.njit(lambda x: x * k)
    return numba.njit(lambda x: inner(x) + 1)


def test_a_long_compile_is_told_once_then_counted():
    out = io.StringIO()
    with jitnotice.compile_notice(out, after=0.0) as state:
        assert _new_kernel(2)(3) == 7
        assert _new_kernel(3)(3) == 10
    lines = out.getvalue().splitlines()
    assert len(lines) == 2, lines
    assert lines[0].startswith("vbgen: numba is compiling") and "cache" in lines[0]
    # two kernels of two functions each; the nested ones are counted, their time once
    assert state.kernels == 4
    assert lines[1] == f"vbgen: numba compiled 4 kernels in {state.seconds:.1f} s; later runs " \
                       "load them from its cache"
    assert 0.0 < state.seconds


def test_a_short_compile_says_nothing_and_the_listener_goes_at_the_end():
    out = io.StringIO()
    with jitnotice.compile_notice(out, after=1e9) as state:
        _new_kernel(4)(1)
    assert out.getvalue() == "" and state.kernels == 2
    _new_kernel(5)(1)                      # after the block: not heard
    assert state.kernels == 2


def test_the_time_loop_commands_run_inside_the_notice(monkeypatch, tmp_path):
    seen = []

    class Notice:
        def __init__(self, stream, after=None):
            seen.append("enter")

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            seen.append("exit")

    monkeypatch.setattr(jitnotice, "compile_notice", Notice)
    assert cli.main(["verify", "no-such-case"]) == 2
    assert seen == ["enter", "exit"]
    seen.clear()
    assert cli.main(["examples", str(tmp_path / "ex")]) == 0
    assert seen == []          # a command without a time loop does not listen


@pytest.mark.parametrize("command", sorted(cli.COMPILING))
def test_every_listed_command_exists(command):
    assert command in cli.COMMANDS
