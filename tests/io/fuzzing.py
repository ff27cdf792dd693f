"""A mutation fuzzer over every reader: seeded, bounded cases run in worker processes.

Seeds are small valid files written by fdtool's writers and the test makers
(:func:`make_seeds`).  A case is ``(seed name, case seed)``: the case seed drives
a ``numpy.random.default_rng`` that picks one to three mutations (bit flips,
byte sets, inserts, deletes, truncation, splices, numeric-field edits in text
files, length-field edits in binary ones) and applies them to the seed's bytes,
so any case can be replayed from its two names alone (:func:`replay`).

Each case runs ``fdtool.read`` in a worker process whose address space is
limited (``RLIMIT_AS``: its size after warming up plus :data:`MEMORY_LIMIT`)
and which is killed after :data:`TIME_LIMIT` s.  A case passes when the read
ends in an :class:`~fdtool.errors.FdtoolError` (any subclass) or in a flight
whose time bases pass :func:`fdtool.io._common.check_flight_times`; any other
exception, a hang, a crash or a peak RSS above the limit is a failure.

The module is also the worker's program (``python fuzzing.py --worker DIR``):
the worker imports only fdtool, numpy and the standard library.
"""

from __future__ import annotations

import json
import os
import re
import select
import shutil
import struct
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

#: a read slower than this (s) is a failure (a hang)
TIME_LIMIT = 10.0
#: a read whose peak resident memory exceeds this (bytes) is a failure; the worker's
#: address space is limited to its warmed-up size plus this, so a bomb cannot take
#: the machine down
MEMORY_LIMIT = 1 << 30

#: seed name -> (file or folder name in the seed folder, format family)
SEEDS = {
    "csv": ("flight.csv", "text"),
    "csv-folder": ("topics", "text"),
    "parquet": ("flight.parquet", "binary"),
    "parquet-plain": ("plain.parquet", "binary"),
    "mcap-json": ("json.mcap", "mcap"),
    "mcap-json-plain": ("json_plain.mcap", "mcap"),
    "mcap-json-lz4": ("json_lz4.mcap", "mcap"),
    "mcap-ros2": ("ros2.mcap", "mcap"),
    "mcap-ros2-lz4": ("ros2_lz4.mcap", "mcap"),
    "mcap-ros2-plain": ("ros2_plain.mcap", "mcap"),
    "mcap-nosummary": ("nosummary.mcap", "mcap"),
    "mat": ("fAttasSeed.mat", "binary"),
    "mat-vectors": ("vectors.mat", "binary"),
    "ascii": ("seed_withHeader.asc", "text"),
    "ulog": ("flight.ulg", "ulog"),
    "dataflash": ("flight.bin", "dataflash"),
}

#: replacements for a number in a text table: the values that broke readers before
NUMBER_EDITS = ("1e30", "-1e30", "nan", "inf", "-inf", "", "9" * 400, "-" + "9" * 400, "0", "-1", "1e-300",
                "1e309", "1700000000000000000", "18446744073709551616", "abc", "NaN", "0x10", "1,5", "  ", "null")
#: values written over a binary length field
LENGTHS = (0, 1, 2, 7, 8, 9, 0x7F, 0xFF, 0x100, 0x7FFF, 0xFFFF, 0x10000, 0x7FFFFFFF, 0xFFFFFFFF, 1 << 32,
           1 << 40, (1 << 63) - 1, 1 << 63, (1 << 64) - 1, 3 << 30)


# --------------------------------------------------------------------------- seeds
def make_seeds(folder: Path) -> dict[str, Path]:
    """Write the seed files (small valid logs of every format) into ``folder``; name -> path."""
    from fdtool.io import write

    from . import makers

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    small = makers.sample_flight(n=40)
    out: dict[str, Path] = {}
    out["csv"] = write(small, folder / SEEDS["csv"][0])
    out["parquet"] = write(small, folder / SEEDS["parquet"][0])
    # uncompressed variants: mutations reach the records inside chunks and pages, not only the codecs
    out["parquet-plain"] = write(small, folder / SEEDS["parquet-plain"][0], compression="none")
    out["mcap-json"] = write(small, folder / SEEDS["mcap-json"][0], compression="zstd", chunk_size=1500)
    out["mcap-json-plain"] = write(small, folder / SEEDS["mcap-json-plain"][0], compression="none", chunk_size=1500)
    out["mcap-json-lz4"] = write(small, folder / SEEDS["mcap-json-lz4"][0], compression="lz4", chunk_size=1500)
    out["mcap-ros2"] = makers.make_ros2_mcap(folder / SEEDS["mcap-ros2"][0], n=30, json_rate_hz=20.0)[0]
    out["mcap-ros2-lz4"] = makers.make_ros2_mcap(folder / SEEDS["mcap-ros2-lz4"][0], n=30, json_rate_hz=20.0,
                                                 compression="lz4")[0]
    out["mcap-ros2-plain"] = makers.make_ros2_mcap(folder / SEEDS["mcap-ros2-plain"][0], n=30, json_rate_hz=20.0,
                                                   compression="none")[0]
    out["mcap-nosummary"] = makers.make_mcap_without_summary(folder / SEEDS["mcap-nosummary"][0], n=30)
    out["ulog"] = makers.make_ulog(folder / SEEDS["ulog"][0], n_att=40, n_air=10, gps_utc_us=1_700_000_000_000_000)[0]
    out["dataflash"] = makers.make_dataflash(folder / SEEDS["dataflash"][0], n=30, gps_week_ms=(2290, 100_000))[0]
    # the legacy formats: a MATLAB v5 data matrix (ATTAS layout width), MATLAB vectors, an FVSysID
    # ASCII table with its title, count, name and unit lines
    from scipy.io import savemat

    tt = 0.04 * np.arange(30)
    M = np.column_stack([tt] + [np.sin(tt * (k + 1)) for k in range(44)])
    savemat(str(folder / SEEDS["mat"][0]), {"fAttasSeed": M, "sarea": 64.0})
    out["mat"] = folder / SEEDS["mat"][0]
    savemat(str(folder / SEEDS["mat-vectors"][0]), {"t": tt[:, None], "z": np.cos(tt)[:, None], "u": tt[:, None]})
    out["mat-vectors"] = folder / SEEDS["mat-vectors"][0]
    rows = "".join(f"  {a:.5f}  {b:.8f}  {c:.6E}\n" for a, b, c in zip(tt, np.sin(tt), np.cos(tt)))
    (folder / SEEDS["ascii"][0]).write_text("Date file: seed.cdf\n2 Variables plus time, with 30 values each\n\n"
                                            "   T   DELV   QDOT\n   S   RAD   RAD/S2\n\n" + rows)
    out["ascii"] = folder / SEEDS["ascii"][0]
    topics = folder / SEEDS["csv-folder"][0]
    topics.mkdir(exist_ok=True)
    makers.make_topic_csvs(topics)
    out["csv-folder"] = topics
    return out


# --------------------------------------------------------------------------- mutations
def _length_fields(data: bytes, family: str) -> list[tuple[int, int]]:
    """(offset, width) of length-like fields of a binary file, found by walking its records."""
    fields: list[tuple[int, int]] = []
    n = len(data)
    if family == "mcap":
        pos = 8
        while pos + 9 <= n and len(fields) < 400:
            op, length = struct.unpack_from("<BQ", data, pos)
            fields.append((pos + 1, 8))
            if op == 0x06 and pos + 9 + 40 <= n:  # chunk: start, end, uncompressed size, crc, compression, records
                fields += [(pos + 9 + 16, 8), (pos + 9 + 28, 4)]
                clen = struct.unpack_from("<I", data, pos + 9 + 28)[0]
                if pos + 9 + 32 + clen + 8 <= n:
                    fields.append((pos + 9 + 32 + clen, 8))
            elif op in (0x03, 0x04) and pos + 9 + 8 <= n:  # schema / channel: ids then a string length
                fields.append((pos + 9 + 2 if op == 0x03 else pos + 9 + 4, 4))
            elif op == 0x07 and pos + 9 + 6 <= n:  # message index: channel, array byte length
                fields.append((pos + 9 + 2, 4))
            if length > n:
                break
            pos += 9 + length
    elif family == "ulog":
        pos = 16
        while pos + 3 <= n and len(fields) < 400:
            (size,) = struct.unpack_from("<H", data, pos)
            fields.append((pos, 2))
            pos += 3 + size
    elif family == "dataflash":
        for m in re.finditer(rb"\xa3\x95\x80", data):  # FMT records: type, length, name, format, columns
            fields += [(m.start() + 3, 1), (m.start() + 4, 1)]
    return fields


def _mutate_text(data: bytes, rng: np.random.Generator) -> bytes:
    """A numeric-field or line edit of a text table."""
    kind = int(rng.integers(4))
    if kind <= 1:
        nums = [m.span() for m in re.finditer(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?", data)]
        if not nums:
            return data
        b = bytearray(data)
        for _ in range(int(rng.integers(1, 4))):
            a, e = nums[int(rng.integers(len(nums)))]
            if e > len(b):
                continue
            b[a:e] = NUMBER_EDITS[int(rng.integers(len(NUMBER_EDITS)))].encode()
        return bytes(b)
    lines = data.split(b"\n")
    if len(lines) < 3:
        return data
    i, j = (int(x) for x in rng.integers(1, len(lines), size=2))
    if kind == 2:  # a repeated or swapped row (duplicate / decreasing stamps)
        if rng.random() < 0.5:
            lines.insert(j, lines[i])
        else:
            lines[i], lines[j] = lines[j], lines[i]
    else:  # a row with a cell more or less, or the header edited
        k = 0 if rng.random() < 0.3 else i
        lines[k] = lines[k] + b",1" if rng.random() < 0.5 else lines[k].rsplit(b",", 1)[0]
    return b"\n".join(lines)


def mutate(data: bytes, family: str, rng: np.random.Generator) -> bytes:
    """One to three seeded mutations of ``data`` (never empty: the empty file is its own test)."""
    b = bytearray(data)
    for _ in range(int(rng.integers(1, 4))):
        n = len(b)
        if n == 0:
            break
        ops = ["flip", "set", "insert", "delete", "truncate", "splice"]
        ops += ["text"] * 3 if family == "text" else ["length"] * 3 if family != "binary" else []
        op = ops[int(rng.integers(len(ops)))]
        if op == "flip":
            for _ in range(int(rng.integers(1, 9))):
                i = int(rng.integers(n))
                b[i] ^= 1 << int(rng.integers(8))
        elif op == "set":
            i = int(rng.integers(n))
            k = int(rng.integers(1, 5))
            b[i:i + k] = bytes([int(rng.choice([0, 0xFF, int(rng.integers(256))])) for _ in range(k)])
        elif op == "insert":
            i = int(rng.integers(n + 1))
            b[i:i] = rng.integers(0, 256, size=int(rng.integers(1, 65)), dtype=np.uint8).tobytes()
        elif op == "delete":
            i = int(rng.integers(n))
            del b[i:i + int(rng.integers(1, 257))]
        elif op == "truncate":
            del b[int(rng.integers(1, n + 1)):]
        elif op == "splice":
            k = int(rng.integers(16, 513))
            i, j = int(rng.integers(n)), int(rng.integers(n))
            block = bytes(b[i:i + k])
            if rng.random() < 0.5:
                b[j:j + len(block)] = block
            else:
                b[j:j] = block
        elif op == "text":
            b = bytearray(_mutate_text(bytes(b), rng))
        elif op == "length":
            fields = _length_fields(bytes(b), family)
            if not fields:
                continue
            off, width = fields[int(rng.integers(len(fields)))]
            v = LENGTHS[int(rng.integers(len(LENGTHS)))] if rng.random() < 0.7 else int(rng.integers(0, 1 << 16))
            if rng.random() < 0.2:
                v = n + int(rng.integers(-64, 64))
            v &= (1 << (8 * width)) - 1
            b[off:off + width] = v.to_bytes(width, "little")
    return bytes(b) if b else bytes(data[:1])


def case_input(seed_dir: Path, seed: str, case_seed: int, out_dir: Path) -> tuple[Path, dict[str, Any]]:
    """Write case ``(seed, case_seed)`` into ``out_dir``; returns the path to read and the reader options.

    MCAP cases are read without CRC checks most of the time: the summary and
    data-section CRCs catch almost every mutation, and the parsing behind them
    is what the fuzzer is for.
    """
    name, family = SEEDS[seed]
    src = Path(seed_dir) / name
    rng = np.random.default_rng(case_seed)
    options: dict[str, Any] = {}
    if family == "mcap":
        options = {"validate_crc": bool(rng.random() < 0.3), "fast": bool(rng.random() < 0.8)}
    out_dir = Path(out_dir)
    if src.is_dir():  # a folder of topic files: one of them mutated
        dst = out_dir / name
        if dst.exists():
            shutil.rmtree(dst)
        shutil.copytree(src, dst)
        files = sorted(dst.iterdir())
        victim = files[int(rng.integers(len(files)))]
        victim.write_bytes(mutate(victim.read_bytes(), family, rng))
        return dst, options
    dst = out_dir / name
    dst.write_bytes(mutate(src.read_bytes(), family, rng))
    return dst, options


def case_seeds(seed: int, n: int) -> list[int]:
    """``n`` case seeds derived from one run seed (each replays its case alone)."""
    return [int(x) for x in np.random.SeedSequence(seed).generate_state(n, dtype=np.uint32)]


# --------------------------------------------------------------------------- one case (in the worker)
def _peak_rss_reset() -> None:
    try:
        with open("/proc/self/clear_refs", "w") as f:  # "5" resets the peak RSS (VmHWM)
            f.write("5")
    except OSError:
        pass


def _peak_rss() -> int:
    """Peak resident memory since the last reset, bytes (the process's peak if it cannot be reset)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def run_case(path: Path, options: dict[str, Any] | None = None) -> dict[str, Any]:
    """Read ``path`` once and classify the outcome (the worker's job; also used by :func:`replay`)."""
    import warnings

    from fdtool.errors import FdtoolError
    from fdtool.io import read
    from fdtool.io._common import check_flight_times

    _peak_rss_reset()
    t = time.perf_counter()
    out: dict[str, Any] = {}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            flight = read(path, **(options or {}))
    except FdtoolError as e:
        msg = str(e)
        out = {"outcome": "error", "kind": type(e).__name__, "message": msg[:300],
               "clear": "\n" not in msg and str(path) in msg}
    except BaseException as e:  # noqa: BLE001 - anything else is what the fuzzer looks for
        import traceback

        tb = traceback.extract_tb(e.__traceback__)
        where = f"{Path(tb[-1].filename).name}:{tb[-1].lineno}" if tb else ""
        out = {"outcome": "failure", "kind": type(e).__name__, "message": f"{str(e)[:300]} at {where}"}
    else:
        try:
            check_flight_times(flight)
            out = {"outcome": "valid", "kind": "", "message": ""}
        except FdtoolError as e:
            out = {"outcome": "failure", "kind": "BadTimeBase", "message": str(e)[:300]}
    out["seconds"] = time.perf_counter() - t
    out["rss"] = _peak_rss()
    if out["rss"] > MEMORY_LIMIT and out["outcome"] != "failure":
        out.update(outcome="failure", kind="Memory", message=f"peak RSS {out['rss']} bytes")
    return out


def _worker(seed_dir: str) -> None:
    """Worker loop: JSON lines of ``[seed, case_seed]`` on stdin, JSON results on the saved stdout."""
    import resource

    proto = os.fdopen(os.dup(1), "w", buffering=1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # readers' libraries print to stdout (pyulog, pymavlink's C indexer)
    os.dup2(devnull, 2)
    sys.stdout = sys.stderr = open(os.devnull, "w")
    work = Path(tempfile.mkdtemp(prefix="fdtool-fuzz-"))
    try:
        for seed in SEEDS:  # warm up: every reader's imports and allocator arenas before the limit
            p = Path(seed_dir) / SEEDS[seed][0]
            if p.exists():
                run_case(p)
        with open("/proc/self/status") as f:
            vm = next(int(ln.split()[1]) * 1024 for ln in f if ln.startswith("VmSize:"))
        limit = vm + MEMORY_LIMIT
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        proto.write(json.dumps({"ready": True}) + "\n")
        for line in sys.stdin:
            seed, cs = json.loads(line)
            try:
                path, options = case_input(Path(seed_dir), seed, int(cs), work)
                res = run_case(path, options)
            except BaseException as e:  # noqa: BLE001 - a fault of the harness itself is reported, not hidden
                res = {"outcome": "failure", "kind": f"harness {type(e).__name__}", "message": str(e)[:300],
                       "seconds": 0.0, "rss": 0}
            proto.write(json.dumps(res) + "\n")
    finally:
        shutil.rmtree(work, ignore_errors=True)


# --------------------------------------------------------------------------- the parent side
@dataclass
class Result:
    """The outcome of one case."""

    seed: str
    case_seed: int
    outcome: str  # "error", "valid" or "failure"
    kind: str = ""
    message: str = ""
    seconds: float = 0.0
    rss: int = 0
    clear: bool = True

    @property
    def replay(self) -> str:
        """The argument of ``benchmarks/fuzz_readers.py --replay`` for this case."""
        return f"{self.seed}:{self.case_seed}"


class _Worker:
    """One worker process, restarted after a hang or a crash."""

    def __init__(self, seed_dir: Path) -> None:
        self.seed_dir = seed_dir
        self.proc: subprocess.Popen | None = None

    def _start(self) -> None:
        env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg")
        self.proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--worker", str(self.seed_dir)],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                     text=True, bufsize=1, env=env)
        line = self._readline(300.0)  # imports and warm-up, on a loaded machine
        if line is None or not json.loads(line).get("ready"):
            self.stop()
            raise RuntimeError("fuzz worker did not start")

    def _readline(self, timeout: float) -> str | None:
        assert self.proc is not None and self.proc.stdout is not None
        ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
        if not ready:
            return None
        line = self.proc.stdout.readline()
        return line or None

    def stop(self) -> None:
        if self.proc is not None:
            if self.proc.poll() is None:
                self.proc.kill()  # our own child, by its handle
            self.proc.wait()
            for s in (self.proc.stdin, self.proc.stdout):
                if s is not None:
                    s.close()
            self.proc = None

    def run(self, seed: str, case_seed: int, timeout: float) -> Result:
        if self.proc is None:
            self._start()
        assert self.proc is not None and self.proc.stdin is not None
        t = time.perf_counter()
        try:
            self.proc.stdin.write(json.dumps([seed, case_seed]) + "\n")
            self.proc.stdin.flush()
            line = self._readline(timeout)
        except (BrokenPipeError, OSError):
            line = None
        if line is None:
            dead = self.proc.poll() is not None
            code = self.proc.returncode
            self.stop()
            if dead:
                return Result(seed, case_seed, "failure", "Crash", f"worker exited with {code}",
                              time.perf_counter() - t)
            return Result(seed, case_seed, "failure", "Hang", f"no answer in {timeout:g} s", time.perf_counter() - t)
        d = json.loads(line)
        res = Result(seed, case_seed, d["outcome"], d.get("kind", ""), d.get("message", ""), d.get("seconds", 0.0),
                     d.get("rss", 0), d.get("clear", True))
        if res.outcome != "failure" and res.seconds > timeout:
            res.outcome, res.kind, res.message = "failure", "Slow", f"read took {res.seconds:.2f} s"
        return res


def run_cases(seed_dir: Path, cases: Sequence[tuple[str, int]], jobs: int = 1,
              timeout: float = TIME_LIMIT) -> list[Result]:
    """Run ``cases`` on ``jobs`` worker processes; results in the order of ``cases``."""
    results: list[Result | None] = [None] * len(cases)
    lock = threading.Lock()
    nxt = [0]
    errors: list[BaseException] = []

    def loop() -> None:
        w = _Worker(Path(seed_dir))
        try:
            while True:
                with lock:
                    i = nxt[0]
                    nxt[0] += 1
                if i >= len(cases):
                    return
                results[i] = w.run(cases[i][0], cases[i][1], timeout)
        except BaseException as e:  # noqa: BLE001 - re-raised in the caller's thread
            errors.append(e)
        finally:
            w.stop()

    threads = [threading.Thread(target=loop, daemon=True) for _ in range(max(1, int(jobs)))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    if errors:
        raise errors[0]
    return [r for r in results if r is not None]


def plan(seeds: Iterable[str], n_cases: int, seed: int) -> list[tuple[str, int]]:
    """``n_cases`` cases spread evenly over ``seeds`` (round robin), from run seed ``seed``."""
    names = list(seeds)
    return [(names[i % len(names)], cs) for i, cs in enumerate(case_seeds(seed, n_cases))]


@dataclass
class Summary:
    """Per-seed figures of a run."""

    cases: int = 0
    errors: int = 0
    valid: int = 0
    failures: list[Result] = field(default_factory=list)
    unclear: list[Result] = field(default_factory=list)
    max_seconds: float = 0.0
    max_rss: int = 0


def summarise(results: Iterable[Result]) -> dict[str, Summary]:
    """Figures per seed: cases, FdtoolErrors, valid reads, failures, unclear messages, max time and RSS."""
    out: dict[str, Summary] = {}
    for r in results:
        s = out.setdefault(r.seed, Summary())
        s.cases += 1
        s.max_seconds = max(s.max_seconds, r.seconds)
        s.max_rss = max(s.max_rss, r.rss)
        if r.outcome == "error":
            s.errors += 1
            if not r.clear:
                s.unclear.append(r)
        elif r.outcome == "valid":
            s.valid += 1
        else:
            s.failures.append(r)
    return out


def replay(seed_dir: Path, spec: str, out_dir: Path) -> tuple[Path, dict[str, Any]]:
    """Re-create case ``"seed:case_seed"`` in ``out_dir`` and read it in this process."""
    seed, _, cs = spec.partition(":")
    path, options = case_input(Path(seed_dir), seed, int(cs), Path(out_dir))
    return path, run_case(path, options)


if __name__ == "__main__" and len(sys.argv) >= 3 and sys.argv[1] == "--worker":
    _worker(sys.argv[2])
