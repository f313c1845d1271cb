"""Behaviour pinned byte for byte: the outputs of tests/golden/record.py (tiny trainings of
every algorithm and env, greedy trajectories, reference scores, and the tables, report and
figures drawn from synthetic stores) must equal the recorded files in tests/golden/data/.

A change meant to alter numbers (a bug fix, a new default) rerecords them with
``python tests/golden/record.py`` and says so in its commit; a refactor must not."""

from __future__ import annotations

import difflib

import pytest
from golden.record import DATA, produce


@pytest.fixture(scope="module")
def outputs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, bytes]:
    return produce(tmp_path_factory.mktemp("golden"))


def _recorded() -> list[str]:
    return sorted(
        str(p.relative_to(DATA)) for p in DATA.rglob("*") if p.is_file() and p.name != "RECORDED"
    )


def test_the_same_files_are_produced(outputs: dict[str, bytes]) -> None:
    assert sorted(outputs) == _recorded()


@pytest.mark.parametrize("name", _recorded())
def test_output_is_byte_identical(outputs: dict[str, bytes], name: str) -> None:
    want = (DATA / name).read_bytes()
    got = outputs.get(name)
    assert got is not None, f"{name} is no longer produced"
    if got != want:
        diff = difflib.unified_diff(
            want.decode(errors="replace").splitlines(),
            got.decode(errors="replace").splitlines(),
            "recorded",
            "now",
            lineterm="",
            n=1,
        )
        pytest.fail(f"{name} differs from the recorded output:\n" + "\n".join(list(diff)[:40]))
