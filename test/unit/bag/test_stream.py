"""A bag read as far as it is readable: a cut copy (no index, the last chunk cut), a
killed recording (never indexed), a damaged chunk in an indexed bag (skipped, its span
told), and files that are no bag at all."""

import math

import pytest

from npfield_ros1.bag import BagError
from npfield_ros1.bag.stream import BagStream

from bag_helpers import write_nav_bag


def _count(path):
    with BagStream(path) as b:
        n = sum(1 for _ in b.messages())
        return n, b.indexed, list(b.skipped), b.topics()


@pytest.fixture(scope="module")
def chunked(tmp_path_factory):
    path = tmp_path_factory.mktemp("stream") / "run.bag"
    write_nav_bag(path, seconds=1.0, chunk_threshold=16384)
    return path


def test_an_indexed_bag_reads_whole(chunked):
    n, indexed, skipped, topics = _count(chunked)
    assert indexed and not skipped and n > 50
    assert "/move_base/stats" in topics and "/tf" in topics


def test_a_cut_copy_reads_up_to_the_cut(chunked, tmp_path):
    full = _count(chunked)[0]
    data = chunked.read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[:len(data) * 6 // 10])
    n, indexed, skipped, topics = _count(cut)
    assert not indexed and 0 < n < full
    assert len(skipped) == 1 and math.isinf(skipped[0].end)
    text = skipped[0].describe(100.0)
    assert "to the end of the recording" in text and "ends inside a chunk" in text and "index" in text


def test_a_killed_recording_reads_by_scanning(tmp_path):
    path = tmp_path / "killed.bag"
    write_nav_bag(path, seconds=1.0, chunk_threshold=16384, abort=True)
    n, indexed, skipped, _ = _count(path)
    assert not indexed and n > 20 and not skipped  # the chunks on disk are whole


def test_a_damaged_chunk_is_skipped_with_its_span(chunked, tmp_path):
    with BagStream(chunked) as b:
        infos = list(b.reader.chunk_infos)
        victim = infos[-2]
        chunk = b.reader.chunks[victim.pos]
        # The record header of a message in the middle of that chunk (stored uncompressed).
        entries = sorted(e for idx in b.reader.indexes.values() for e in idx if e.chunk_pos == victim.pos)
        offset = entries[len(entries) // 2].offset
    full = _count(chunked)[0]
    data = bytearray(chunked.read_bytes())
    data[chunk.datapos + offset:chunk.datapos + offset + 8] = b"\xff" * 8
    bad = tmp_path / "bad.bag"
    bad.write_bytes(bytes(data))
    n, indexed, skipped, _ = _count(bad)
    assert indexed and 0 < n < full
    assert len(skipped) == 1 and "chunk at byte %d" % victim.pos in skipped[0].reason
    assert skipped[0].start == pytest.approx(1e-9 * victim.start_time)
    assert n >= full - len(entries)  # the other chunks are read whole


@pytest.mark.parametrize("content", [b"", b"not a bag at all", b"#ROSBAG V2.0\n" + b"\x00" * 40])
def test_not_a_bag(tmp_path, content):
    path = tmp_path / "x.bag"
    path.write_bytes(content)
    with pytest.raises(BagError, match="x.bag"):
        _count(path)


def test_no_such_file(tmp_path):
    with pytest.raises(BagError, match="no such file"):
        _count(tmp_path / "missing.bag")
