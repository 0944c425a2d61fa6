"""stzlab.data.formats.source: NUL padding found from the end of the file, reading only what holds text.

A preallocated log padded with NUL bytes to its end (a sparse 2 GB file, or zeros written
out) must cost what its text costs: the trailing hole is found with SEEK_HOLE (no bytes
read) and the rest is read backwards in blocks. The bytes read are counted, so a reader
that reads the padding turns these red whatever the machine's speed.
"""

import os

import pytest

from stzlab import data
from stzlab.data.formats import source
from stzlab.recordmeta import meta_of

TEXT = "time,shear_stress\n" + "".join(f"{0.1 * i:.1f},{5 + 0.01 * i:.2f}\n" for i in range(500))


class Counting:
    """``open`` for stzlab.data.formats.source that counts the bytes read through it."""

    def __init__(self):
        self.bytes = 0

    def __call__(self, path, mode="r", *args, **kw):
        handle = open(path, mode, *args, **kw)  # noqa: SIM115 (returned to the caller's with)
        counter, read = self, handle.read

        def counted(*a):
            out = read(*a)
            counter.bytes += len(out)
            return out

        handle.read = counted
        return handle


def _sparse(path, size):
    path.write_text(TEXT)
    os.truncate(path, size)
    with open(path, "rb") as handle:
        if os.lseek(handle.fileno(), 0, os.SEEK_HOLE) >= size:
            pytest.skip("this filesystem does not report holes (SEEK_HOLE)")
    return path


@pytest.mark.parametrize("size", [1 << 26, 1 << 30])
def test_a_sparse_padding_is_found_without_reading_it(tmp_path, monkeypatch, size):
    path = _sparse(tmp_path / f"log_{size}.csv", size)
    counting = Counting()
    monkeypatch.setattr(source, "open", counting, raising=False)
    source._padding_start.cache_clear()
    assert source.nul_padding_start(path) == len(TEXT.encode())
    assert counting.bytes < 1 << 16  # the last byte and the last data extent (fs blocks): never the hole
    before = counting.bytes
    assert source.nul_padding_start(path) == len(TEXT.encode())  # asked again: cached
    assert counting.bytes == before


def test_written_zeros_are_read_in_blocks_and_the_text_end_is_exact(tmp_path):
    # another shape: zeros really written (no hole), the text ending one byte past a block
    head = ("x" * (source._BLOCK - 1) + "\n").encode() + b"7\n"
    path = tmp_path / "written.csv"
    path.write_bytes(head + bytes(3 * source._BLOCK + 5))
    source._padding_start.cache_clear()
    assert source.nul_padding_start(path) == len(head)
    path.write_bytes(head)  # no padding: the last byte alone decides
    assert source.nul_padding_start(path) is None


def test_a_file_that_is_all_hole_has_its_padding_at_zero(tmp_path):
    path = tmp_path / "empty_but_big.bin"
    path.write_bytes(b"")
    os.truncate(path, 1 << 24)
    source._padding_start.cache_clear()
    assert source.nul_padding_start(path) == 0


def test_the_padded_record_reads_as_its_text_with_one_note(tmp_path):
    path = _sparse(tmp_path / "run.csv", 1 << 28)
    table = data.read(path)
    assert len(table) == 500
    assert table["shear_stress"].iloc[-1] == pytest.approx(5 + 0.01 * 499)
    notes = [w for w in meta_of(table).warnings if "NUL bytes" in w]
    assert notes == [
        (f"NUL bytes from byte {len(TEXT)} to the end of the file ignored (a preallocated or truncated export?)")
    ]
