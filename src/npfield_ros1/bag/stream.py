"""A ROS 1 bag's messages, streamed, from whatever part of the file is readable.

An indexed bag is read through rosbags' reader (its index: time order, one chunk in
memory at a time); a chunk that does not decompress or parse is skipped and its time
span reported, where rosbags' own iterator would stop at it. A bag without a usable
index (``rosbag record`` killed: ``.bag.active`` with no index; a copy cut short: the
index gone and the last chunk cut) is read by walking its records from the start, as
``rosbag reindex`` does, up to the first record that cannot be read.

Why partly by hand: rosbags refuses unindexed bags and stops at the first bad chunk, and
no other maintained ROS-free library reads either; the record parsing itself (headers,
decompressors) is rosbags'.
"""

import heapq
import math
import os
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
from typing import Dict, Iterator, List, Optional, Tuple

from npfield_ros1.bag.errors import BagError

OP_MSGDATA, OP_CHUNK, OP_CHUNK_INFO, OP_CONNECTION = 2, 5, 6, 7  # rosbag 2.0 record types


@dataclass
class Skipped:
    """A part of the bag that could not be read: bag times [s] (nan where unknown, inf:
    to the end of the recording)."""

    start: float
    end: float
    reason: str

    def describe(self, t0: float = 0.0) -> str:
        """One line, times in seconds from ``t0`` (the bag's first message)."""
        def t(v):
            return "?" if math.isnan(v) else "%.1f s" % (v - t0)
        if math.isinf(self.end):
            return "skipped from %s to the end of the recording: %s" % (t(self.start), self.reason)
        return "skipped %s to %s: %s" % (t(self.start), t(self.end), self.reason)


def _absolute(conn):
    """rosbag record stores a topic under the name it was given: a relative one ("map") is
    in the recorder's namespace, the root unless told otherwise."""
    return conn if conn.topic.startswith("/") else conn._replace(topic="/" + conn.topic)


def _rosbags():
    from rosbags.rosbag1 import reader

    return reader


class BagStream:
    """``with BagStream(path) as bag``: ``bag.connections`` (rosbags Connections),
    ``bag.counts`` (messages per connection id), ``bag.messages(connections)`` yielding
    (connection, time [ns], raw bytes), ``bag.skipped`` (filled while reading) and
    ``bag.indexed``."""

    def __init__(self, path):
        self.path = Path(path)
        self.reader = None
        self.indexed = True
        self.connections = []
        self.counts: Dict[int, int] = {}
        self.skipped: List[Skipped] = []
        self.start = self.end = None  # ns, of the readable messages (None: none)
        self.why_scanned = ""  # why the index was not used

    # -- opening -------------------------------------------------------------------------
    def __enter__(self):
        rb = _rosbags()
        if not self.path.is_file():
            raise BagError("%s: no such file" % self.path)
        reader = rb.Reader(self.path)
        try:
            reader.open()
        except OSError as exc:
            raise BagError("%s: cannot read: %s" % (self.path, exc)) from None
        except Exception as exc:  # ReaderError, or struct/index errors of a damaged index
            text = str(exc)
            if isinstance(exc, rb.ReaderError) and ("magic" in text or "empty" in text or "version" in text
                                                    or "encryption" in text):
                raise BagError("%s: not a readable ROS 1 bag: %s" % (self.path, text.rstrip("."))) from None
            self.indexed = False
            self._scan_connections("no index (the recording was not closed)" if "not indexed" in text else
                                   "the index is missing or damaged (the file was cut short?)")
            return self
        self.reader = reader
        self.connections = [_absolute(c) for c in reader.connections]
        self.counts = {c.id: len(reader.indexes.get(c.id, ())) for c in self.connections}
        if reader.chunk_infos:
            self.start, self.end = reader.start_time, reader.end_time
        return self

    def __exit__(self, *exc):
        if self.reader is not None:
            self.reader.close()
            self.reader = None
        return False

    def topics(self) -> List[str]:
        return sorted({c.topic for c in self.connections})

    # -- reading -------------------------------------------------------------------------
    def messages(self, connections=()) -> Iterator[Tuple[object, int, bytes]]:
        wanted = {c.id for c in (connections or self.connections)}
        if self.indexed:
            yield from self._indexed(wanted)
        else:
            yield from self._scan(wanted)

    def _indexed(self, wanted) -> Iterator[Tuple[object, int, bytes]]:
        """rosbags' Reader.messages, chunk by chunk: a chunk that fails is skipped (its
        span reported) instead of ending the iteration."""
        rb, r = _rosbags(), self.reader
        conns = {c.id: c for c in self.connections}
        infos = {ci.pos: ci for ci in r.chunk_infos}
        bad, current = set(), (None, None)
        for entry in heapq.merge(*[r.indexes[i] for i in sorted(wanted)]):
            if entry.chunk_pos in bad:
                continue
            try:
                if current[0] != entry.chunk_pos:
                    chunk = r.chunks[entry.chunk_pos]
                    r.bio.seek(chunk.datapos)
                    current = (entry.chunk_pos, BytesIO(chunk.decompressor(rb.read_bytes(r.bio, chunk.datasize))))
                data = current[1]
                data.seek(entry.offset)
                while True:
                    header = rb.Header.read(data)
                    if header.get_uint8("op") != OP_CONNECTION:
                        break
                    data.seek(rb.read_uint32(data), os.SEEK_CUR)
                if header.get_uint8("op") != OP_MSGDATA:
                    raise rb.ReaderError("expected message data")
                raw = rb.read_bytes(data, rb.read_uint32(data))
                conn = conns[header.get_uint32("conn")]
            except Exception as exc:  # rosbags' ReaderError, lz4/bz2 errors, struct errors: a damaged chunk
                bad.add(entry.chunk_pos)
                ci = infos.get(entry.chunk_pos)
                span = (1e-9 * ci.start_time, 1e-9 * ci.end_time) if ci else (math.nan, math.nan)
                self.skipped.append(Skipped(span[0], span[1], "chunk at byte %d unreadable (%s)" % (entry.chunk_pos, exc)))
                current = (None, None)
                continue
            yield conn, entry.time, raw

    def _records(self, limit_note: Optional[List[str]] = None):
        """(op, header, payload bytes) of every complete record inside the file's chunks,
        in file order; stops at the first incomplete or unreadable one and says where."""
        rb = _rosbags()
        size = self.path.stat().st_size
        with self.path.open("rb") as f:
            try:
                f.readline()  # the magic line, checked by rosbags' open already
                rb.Header.read(f)
                f.seek(rb.read_uint32(f), os.SEEK_CUR)  # the bag header's padding
            except rb.ReaderError as exc:
                self._cut(limit_note, "the bag header is unreadable (%s)" % exc)
                return
            chunks = 0
            while True:
                pos = f.tell()
                if pos >= size:
                    return
                try:
                    header = rb.Header.read(f)
                    op = header.get_uint8("op")
                    n = rb.read_uint32(f)
                    payload = f.read(n)
                except rb.ReaderError as exc:
                    self._cut(limit_note, "record at byte %d of %d unreadable (%s)" % (pos, size, exc))
                    return
                short = len(payload) < n
                if op == OP_CHUNK:
                    chunks += 1
                    yield from self._chunk_records(header, payload, short, pos, size, limit_note)
                    if short:
                        return
                elif op == OP_CHUNK_INFO or (op == OP_CONNECTION and chunks):
                    return  # the index section: every chunk precedes it, nothing more to read
                elif op in (OP_CONNECTION, OP_MSGDATA):  # an unchunked bag keeps them at the top level
                    if short:
                        self._cut(limit_note, "the file ends inside a record at byte %d of %d" % (pos, size))
                        return
                    yield op, header, payload

    def _chunk_records(self, header, payload, short, pos, size, limit_note):
        rb = _rosbags()
        compression = header.get_string("compression")
        try:
            if compression == "lz4":
                from lz4.frame import LZ4FrameDecompressor

                # The complete blocks of a frame cut short (rosbag's recorder writes a chunk
                # as one 1 MB block: its cut chunk is lost whole).
                data = LZ4FrameDecompressor().decompress(payload) if short else rb.decompressors["lz4"](payload)
            elif compression in rb.decompressors:
                data = rb.decompressors[compression](payload)
            else:
                raise rb.ReaderError("compression %r is not supported" % compression)
        except Exception as exc:  # a corrupt frame
            if not short:
                self._cut(limit_note, "chunk at byte %d does not decompress (%s)" % (pos, exc))
            data = b""
        bio, complete = BytesIO(data), True
        while bio.tell() < len(data):
            try:
                h = rb.Header.read(bio)
                body = rb.read_bytes(bio, rb.read_uint32(bio))
            except rb.ReaderError:
                complete = False
                break
            yield h.get_uint8("op"), h, body
        if short or not complete:
            self._cut(limit_note, "the file ends inside a chunk at byte %d of %d" % (pos, size))

    def _cut(self, note, reason):
        if note is not None and not note:
            note.append(reason)

    def _scan_connections(self, why: str) -> None:
        """The pre-pass of an unindexed bag: connections, counts, the readable span."""
        rb = _rosbags()
        from rosbags.interfaces import Connection, ConnectionExtRosbag1, MessageDefinition, MessageDefinitionFormat
        from rosbags.typesys.msg import normalize_msgtype

        conns, counts, note = {}, {}, []
        try:
            for op, h, body in self._records(note):
                if op == OP_CONNECTION:
                    cid = h.get_uint32("conn")
                    if cid in conns:
                        continue
                    d = rb.Header.read(BytesIO(len(body).to_bytes(4, "little") + body))  # the fields, length-prefixed
                    latching = d.get_string("latching") if "latching" in d else None
                    conns[cid] = Connection(
                        cid, rb.normalize(h.get_string("topic")), normalize_msgtype(d.get_string("type")),
                        MessageDefinition(MessageDefinitionFormat.MSG, d.get_string("message_definition")),
                        d.get_string("md5sum"), 0,
                        ConnectionExtRosbag1(d.get_string("callerid") if "callerid" in d else None,
                                             int(latching) if latching not in (None, "") else None), None)
                elif op == OP_MSGDATA:
                    cid, t = h.get_uint32("conn"), h.get_time("time")
                    counts[cid] = counts.get(cid, 0) + 1
                    self.start = t if self.start is None else min(self.start, t)
                    self.end = t if self.end is None else max(self.end, t)
        except rb.ReaderError as exc:
            note = note or [str(exc)]
        if not conns:
            raise BagError("%s: not a readable ROS 1 bag: %s, and scanning its records found no message"
                           % (self.path, why))
        self.connections = [_absolute(conns[k]) for k in sorted(conns)]
        self.counts = counts
        self.why_scanned = why
        if note:
            end = 1e-9 * self.end if self.end is not None else math.nan
            self.skipped.append(Skipped(end, math.inf, "%s; %s" % (note[0], why)))

    def _scan(self, wanted) -> Iterator[Tuple[object, int, bytes]]:
        conns = {c.id: c for c in self.connections}
        for op, h, body in self._records(None):
            if op == OP_MSGDATA:
                cid = h.get_uint32("conn")
                if cid in wanted and cid in conns:
                    yield conns[cid], h.get_time("time"), body
