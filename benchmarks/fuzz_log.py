"""Mutation fuzzing of the MCAP log reader over a real log.

Writes a real 4-chunk log (``scenarios/hardware-like.toml``, as ``embcore run … --mcap`` does;
``--log`` takes another), reads it intact as the truth, then runs ``--cases`` seeded mutated
copies through ``read_log`` in a worker process. A case is 1–3 mutations: bit flips, byte sets,
0xff runs, truncations at any offset and exactly at a chunk's end, chunk header edits
(``uncompressed_size`` ±1 or more, the compressed length, the CRC), record length edits
(±1, a flipped top byte), inserted and deleted bytes.

The oracle for every case: the worker answers within ``--timeout`` seconds (else a hang: the
worker is killed and restarted), does not die (a crash), raises no "internal error" (a caught
Rust panic), and either raises ``LogError`` or returns rows that equal the true rows at the
same index bitwise (a prefix), with a warning whenever rows are missing. The counts: ``full``
(all rows, no warning), ``all_rows_with_warning`` (damage outside the rows, e.g. in the
summary), ``prefix_with_warning``, ``log_error``, and the findings: ``hangs``, ``panics``,
``crashes``, ``damaged_rows_yielded``, ``silent_truncations``.

    python benchmarks/fuzz_log.py --cases 20000 --seed 0

Prints the counts and, as its last line, one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import select
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
MAGIC = b"\x89MCAP0\r\n"
CHUNK = 0x06
KINDS = ("flip", "set", "ones", "cut", "cut_at_chunk_end", "chunk_size", "chunk_length", "chunk_crc",
         "record_length", "insert", "delete")  # fmt: skip


def records(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, opcode, total length) of the top-level records of an intact MCAP file."""
    out, at = [], len(MAGIC)
    while at + 9 <= len(data) - len(MAGIC):
        length = int.from_bytes(data[at + 1 : at + 9], "little")
        out.append((at, data[at], 9 + length))
        at += 9 + length
    return out


def _add(data: bytearray, at: int, width: int, delta: int) -> None:
    value = (int.from_bytes(data[at : at + width], "little") + delta) % (1 << (8 * width))
    data[at : at + width] = value.to_bytes(width, "little")


def mutate(data: bytes, layout: list[tuple[int, int, int]], rng: random.Random) -> tuple[bytes, list[str]]:
    """1–3 random mutations of ``data`` (offsets from the intact ``layout``) and their description."""
    out = bytearray(data)
    chunks = [(at, length) for at, op, length in layout if op == CHUNK]
    done = []
    for _ in range(rng.randint(1, 3)):
        kind = rng.choice(KINDS)
        n = len(out)
        if n == 0:
            break
        at = rng.randrange(n)
        if kind == "flip":
            bit = rng.randrange(8)
            out[at] ^= 1 << bit
            done.append(f"flip bit {bit} at {at}")
        elif kind == "set":
            value = rng.randrange(256)
            out[at] = value
            done.append(f"set {at} = {value:#04x}")
        elif kind == "ones":
            count = rng.randint(1, 1000)
            out[at : at + count] = b"\xff" * len(out[at : at + count])
            done.append(f"0xff × {count} at {at}")
        elif kind == "cut":
            del out[at:]
            done.append(f"cut at {at}")
        elif kind == "cut_at_chunk_end":
            start, length = rng.choice(chunks)
            del out[start + length :]
            done.append(f"cut at the end of the chunk at {start} ({start + length})")
        elif kind in ("chunk_size", "chunk_length", "chunk_crc"):
            start, _ = rng.choice(chunks)
            # chunk body: start time u64, end time u64, uncompressed_size u64, crc u32, compression, records
            field, width = {"chunk_size": (start + 25, 8), "chunk_crc": (start + 33, 4)}.get(kind, (start + 37 + 4 + 4, 8))
            delta = rng.choice([1, -1, 2, -7, 1 << 20, 1 << 62, rng.randrange(1, 1 << 16)])
            if field + width <= len(out):
                _add(out, field, width, delta)
            done.append(f"{kind} {delta:+d} of the chunk at {start}")
        elif kind == "record_length":
            start, op, _ = rng.choice(layout)
            if rng.random() < 0.5:
                delta = rng.choice([1, -1, 9, -9, 1 << 32])
                if start + 9 <= len(out):
                    _add(out, start + 1, 8, delta)
                done.append(f"length {delta:+d} of the record (opcode {op:#04x}) at {start}")
            else:
                byte = rng.randrange(1, 9)
                if start + byte < len(out):
                    out[start + byte] ^= 0xFF
                done.append(f"length byte {byte - 1} flipped of the record (opcode {op:#04x}) at {start}")
        elif kind == "insert":
            extra = bytes(rng.randrange(256) for _ in range(rng.randint(1, 64)))
            out[at:at] = extra
            done.append(f"insert {len(extra)} bytes at {at}")
        else:
            count = rng.randint(1, 64)
            del out[at : at + count]
            done.append(f"delete {count} bytes at {at}")
    return bytes(out), done


def case_bytes(data: bytes, layout: list[tuple[int, int, int]], seed: int, index: int) -> tuple[bytes, list[str]]:
    return mutate(data, layout, random.Random(f"{seed}:{index}"))


# --- worker: reads one case per stdin line, answers one JSON line --------------------------


def worker(log: str, truth_path: str, seed: int) -> None:
    from embcore import _core
    from embcore.errors import EmbcoreError, LogError

    data = Path(log).read_bytes()
    layout = records(data)
    truth = dict(np.load(truth_path))
    rows = len(truth["time"])
    scratch = Path(truth_path).parent / f"case-{os.getpid()}.mcap"  # removed with the parent's folder
    for line in sys.stdin:
        index = int(line)
        mutated, _ = case_bytes(data, layout, seed, index)
        scratch.write_bytes(mutated)
        try:
            columns, warning, _, _ = _core.read_log(str(scratch))
        except LogError:
            outcome = "error"
        except EmbcoreError as error:
            outcome = "panic" if "internal error" in str(error) else "other_error"
        else:
            n = len(columns["time"])
            same = list(columns) == list(truth) and n <= rows and all(
                np.array_equal(columns[k].view(np.uint64), truth[k][:n].view(np.uint64)) for k in truth
            )
            if not same:
                outcome = "damaged"
            elif warning is None:
                outcome = "full" if n == rows else "silent"
            else:
                outcome = "warned_full" if n == rows else "prefix"
        print(json.dumps({"index": index, "outcome": outcome}), flush=True)


# --- parent ------------------------------------------------------------------------------


def write_log(folder: Path) -> Path:
    from embcore.run import run_scenario
    from embcore.scenario import load_scenario

    path = folder / "hw.mcap"
    run_scenario(load_scenario(ROOT / "scenarios" / "hardware-like.toml"), log_path=path, progress=False)
    return path


def start_worker(log: Path, truth: Path, seed: int) -> subprocess.Popen[str]:
    command = [sys.executable, os.fspath(Path(__file__).resolve()), "--worker", os.fspath(log), os.fspath(truth), "--seed", str(seed)]
    return subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)


def run(cases: int, seed: int, timeout: float, log: Path | None) -> dict[str, object]:
    with tempfile.TemporaryDirectory(prefix="fuzz-log-") as folder:
        return run_in(Path(folder), cases, seed, timeout, log)


def run_in(folder: Path, cases: int, seed: int, timeout: float, log: Path | None) -> dict[str, object]:
    from embcore import _core

    log = log if log is not None else write_log(folder)
    data = log.read_bytes()
    layout = records(data)
    columns, warning, _, _ = _core.read_log(os.fspath(log))
    if warning is not None:
        raise SystemExit(f"the log to fuzz is itself damaged: {warning}")
    truth = folder / "truth.npz"
    np.savez(truth, **columns)
    counts: Counter[str] = Counter()
    findings: list[str] = []
    child = start_worker(log, truth, seed)
    started = time.perf_counter()
    for index in range(cases):
        assert child.stdin is not None and child.stdout is not None
        try:
            child.stdin.write(f"{index}\n")
            child.stdin.flush()
            ready, _, _ = select.select([child.stdout], [], [], timeout)
            line = child.stdout.readline() if ready else None
        except BrokenPipeError:
            line = ""
        if line:
            outcome = json.loads(line)["outcome"]
        else:
            outcome = "hang" if line is None else "crash"
            child.kill()
            child.wait()
            child = start_worker(log, truth, seed)
        counts[outcome] += 1
        if outcome not in ("full", "warned_full", "prefix", "error"):
            findings.append(f"case {index}: {outcome}: {'; '.join(case_bytes(data, layout, seed, index)[1])}")
    seconds = time.perf_counter() - started
    assert child.stdin is not None
    child.stdin.close()
    child.wait()
    return {
        "cases": cases,
        "seed": seed,
        "log_bytes": len(data),
        "log_rows": len(columns["time"]),
        "chunks": sum(op == CHUNK for _, op, _ in layout),
        "seconds": round(seconds, 2),
        "cases_per_s": round(cases / seconds, 1),
        "full": counts["full"],
        "all_rows_with_warning": counts["warned_full"],
        "prefix_with_warning": counts["prefix"],
        "log_error": counts["error"],
        "hangs": counts["hang"],
        "panics": counts["panic"],
        "crashes": counts["crash"] + counts["other_error"],
        "damaged_rows_yielded": counts["damaged"],
        "silent_truncations": counts["silent"],
        "findings": findings[:20],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=20.0, help="seconds a case may take before it counts as a hang")
    parser.add_argument("--log", type=Path, default=None, help="fuzz this intact embcore log instead")
    parser.add_argument("--worker", nargs=2, metavar=("LOG", "TRUTH"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(args.worker[0], args.worker[1], args.seed)
        return
    result = run(args.cases, args.seed, args.timeout, args.log)
    print(f"read_log fuzzing: {result['cases']} cases (seed {result['seed']}) over a {result['log_bytes']} byte log, "
          f"{result['log_rows']} rows in {result['chunks']} chunks; {result['seconds']} s ({result['cases_per_s']} cases/s)")  # fmt: skip
    for key in ("full", "all_rows_with_warning", "prefix_with_warning", "log_error", "hangs", "panics", "crashes", "damaged_rows_yielded", "silent_truncations"):
        print(f"  {key:22s} {result[key]}")
    for finding in result["findings"]:  # type: ignore[attr-defined]
        print("  " + finding)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
