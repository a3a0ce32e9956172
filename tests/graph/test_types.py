from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from petriflow.graph import conforms, is_compatible, type_name


class A:
    pass


class B(A):
    pass


@pytest.mark.parametrize(("src", "dst", "ok"), [
    (Any, int, True), (int, Any, True), (B, A, True), (A, B, False), (int, str, False),
    (int, int | str, True), (int | str, int, False), (int | bool, int, True),
    (list[B], list[A], True), (list[A], list[B], False), (list[int], tuple[int], False),
    (list[int], list, True), (dict[str, B], dict[str, A], True),
])
def test_compatibility_lattice(src: object, dst: object, ok: bool) -> None:
    assert is_compatible(src, dst) is ok


@given(st.sampled_from([object, A, B, int, bool, str, Any]))
def test_compatibility_is_reflexive(tp: object) -> None:
    assert is_compatible(tp, tp)


def test_type_names_read_like_annotations() -> None:
    assert [type_name(t) for t in (A, list[int], Any, int | None)] == [
        "A", "list[int]", "Any", "int | None"]


@pytest.mark.parametrize(("value", "tp", "ok"), [
    (3, int, True), (np.int64(3), int, True), (3, float, True), (np.float32(1), float, True),
    (True, int, True), (2.5, int, False), ("t", int, False), (B(), A, True), (A(), B, False),
    ([1], list[str], True), ((1,), list[int], False), (3, int | str, True), (b"", int | str, False),
    (None, int, False), (None, int | None, True), ("x", Any, True), (A(), object, True),
])
def test_messages_conform_to_their_port_type(value: object, tp: object, ok: bool) -> None:
    assert conforms(value, tp) is ok
