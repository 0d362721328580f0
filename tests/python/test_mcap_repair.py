"""`armctl replay FILE --repair OUT` on a recording cut off as a SIGKILL leaves it.

The truncated fixture is made here: a recording with small chunks (written by the real recorder
thread, `record_synthetic`), cut in the middle of a chunk, without data-end, summary or footer.
The strict Python reader (CRC validation on, seeking reader that needs the summary and footer)
refuses it; after the repair it reads the file whole, with a summary whose counts match, and
every message of every complete chunk is there with the bytes it had.
"""

import json
import os
import subprocess
import tempfile

import pytest
from mcap.exceptions import EndOfFile
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap_ros2.decoder import DecoderFactory

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CYCLES = 3000
CHUNK_BYTES = 64 * 1024


def run(args):
    return subprocess.run(args, cwd=REPO, check=True, capture_output=True, text=True)


def messages_until_error(path):
    """(topic, sequence, log_time, data) of every message a lenient stream reader delivers
    before the cut (whole chunks only: a chunk record is read whole before its messages)."""
    out = []
    topics = {}
    with open(path, "rb") as f:
        try:
            for r in StreamReader(f).records:
                if isinstance(r, Channel):
                    topics[r.id] = r.topic
                elif isinstance(r, Message):
                    out.append((topics[r.channel_id], r.sequence, r.log_time, r.data))
        except EndOfFile:
            pass
    return out


@pytest.fixture(scope="module")
def truncated():
    with tempfile.TemporaryDirectory() as d:
        out = run(
            ["cargo", "run", "-q", "-p", "armd-daemon", "--example", "record_synthetic", "--", d, str(CYCLES), str(CHUNK_BYTES)]
        )
        full = out.stdout.strip().splitlines()[-1]
        with open(full, "rb") as f:
            chunks = SeekingReader(f).get_summary().chunk_indexes
        assert len(chunks) > 6, len(chunks)
        # Cut the fifth chunk in half: what a SIGKILL while it was being written leaves.
        c = chunks[4]
        cut = c.chunk_start_offset + c.chunk_length // 2
        with open(full, "rb") as f:
            data = f.read()
        cut_path = os.path.join(d, "killed.mcap")
        with open(cut_path, "wb") as f:
            f.write(data[:cut])
        yield d, full, cut_path


def test_the_strict_reader_refuses_the_truncated_file(truncated):
    _, _, cut = truncated
    with open(cut, "rb") as f:
        with pytest.raises(Exception):
            reader = SeekingReader(f, validate_crcs=True)
            list(reader.iter_messages())


def test_repaired_file_reads_strictly_with_every_complete_chunk(truncated):
    d, full, cut = truncated
    out = os.path.join(d, "repaired.mcap")
    r = run(["cargo", "run", "-q", "-p", "armctl", "--", "replay", cut, "--repair", out])
    assert "repaired" in r.stdout, r.stdout + r.stderr
    kept = messages_until_error(cut)
    # The four chunks before the cut survive, and not the partial fifth.
    with open(full, "rb") as f:
        chunks = [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]
    in_first_four = sum(isinstance(r, Message) for c in chunks[:4] for r in breakup_chunk(c))
    assert len(kept) == in_first_four > 0
    with open(out, "rb") as f:
        reader = SeekingReader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == len(kept)
        got = [(ch.topic, m.sequence, m.log_time, m.data) for _, ch, m in reader.iter_messages(log_time_order=False)]
        assert got == kept
        # The schemas still decode (same channels, same ros2msg text).
        js = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/joint_states"])]
        assert len(js) == sum(1 for t, *_ in kept if t == "/joint_states")
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert meta["armd"]["robot"] == "puma560"
        assert reader.get_header().profile == "ros2"
    # armctl reads it as finished, the same cycles as the truncated original.
    s_cut = run(["cargo", "run", "-q", "-p", "armctl", "--", "replay", cut, "--summary", "--json"]).stdout
    s_rep = run(["cargo", "run", "-q", "-p", "armctl", "--", "replay", out, "--summary", "--json"]).stdout
    a, b = json.loads(s_cut), json.loads(s_rep)
    assert a["cycles"] == b["cycles"] > 0
    assert b["files"][0]["finished"] is True and a["files"][0]["finished"] is False
