from __future__ import annotations

from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from petriflow.graph import is_compatible, type_name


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
