"""Recording.load reads the archive's headers first: a crafted archive is refused in one
line before anything large is decompressed."""

from __future__ import annotations

import io
import subprocess
import sys
import textwrap
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest

import swarmsim
from swarmsim.simulation import Recording, RecordingError, simulate

TINY = swarmsim.Instance(
    swarmsim.Domain([(0, 0), (4, 0), (4, 3), (0, 3)], [[(1.5, 1), (2.5, 1), (2.5, 2)]]),
    positions=[(0.5, 0.5), (3.5, 2.5), (3.5, 0.5)],
    radius=0.1,
)


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> Path:
    sched = swarmsim.plan(TINY, "greedy")
    rec = simulate(TINY, sched, ghost=True, frame_rate=2.0)
    path = tmp_path_factory.mktemp("rec") / "good.npz"
    rec.save(path)
    return path


_ZEROS = bytes(1 << 24)


class _ZeroDeflater:
    """A raw deflate compressor that compresses the chunk :data:`_ZEROS` once: after a
    full flush the compressor starts afresh, so every later copy of the chunk compresses
    to the same bytes.  Makes a 4.5 GB member of zeros in seconds, not minutes."""

    def __init__(self) -> None:
        self._c = zlib.compressobj(9, zlib.DEFLATED, -15)
        self._zeros: bytes | None = None

    def compress(self, data: bytes) -> bytes:
        # Every call ends in a full flush, so each starts from a fresh state.
        if data is _ZEROS and self._zeros is not None:
            return self._zeros
        out = self._c.compress(data) + self._c.flush(zlib.Z_FULL_FLUSH)
        if data is _ZEROS:
            self._zeros = out
        return out

    def flush(self) -> bytes:
        return self._c.flush()


def _craft(
    good: Path, out: Path, replace: dict[str, tuple[tuple[int, ...], str]], extra: bool = False
) -> None:
    """A copy of ``good`` with members replaced by zero-filled arrays of the given shape and
    dtype, deflated in chunks as they are written (never held in memory); ``extra``: the
    crafted member goes under an unknown name instead."""
    with (
        zipfile.ZipFile(good) as src,
        zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as dst,
    ):
        for info in src.infolist():
            if info.filename.removesuffix(".npy") not in replace:
                dst.writestr(info.filename, src.read(info))
        for key, (shape, dtype) in replace.items():
            name = "padding" if extra else key
            with dst.open(f"{name}.npy", "w", force_zip64=True) as fh:
                fh._compressor = _ZeroDeflater()  # type: ignore[attr-defined]
                header = io.BytesIO()
                np.lib.format.write_array_header_2_0(
                    header, {"descr": np.dtype(dtype).str, "fortran_order": False, "shape": shape}
                )
                fh.write(header.getvalue())  # magic, version and header
                left = int(np.prod(shape)) * np.dtype(dtype).itemsize
                while left > 0:
                    fh.write(_ZEROS if left >= len(_ZEROS) else bytes(left))
                    left -= len(_ZEROS)


def test_strings_as_times_are_one_line(saved: Path, tmp_path: Path) -> None:
    with np.load(saved) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["times"] = np.array(["a"] * len(arrays["times"]))
    bad = tmp_path / "strings.npz"
    np.savez(bad, **arrays)
    with pytest.raises(RecordingError, match=r"strings\.npz: entry 'times' must hold numbers"):
        Recording.load(bad)


def test_shapes_that_disagree_are_refused_from_the_headers(saved: Path, tmp_path: Path) -> None:
    with np.load(saved) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["positions"] = arrays["positions"][:-1]
    bad = tmp_path / "short.npz"
    np.savez(bad, **arrays)
    with pytest.raises(RecordingError, match=r"short\.npz: inconsistent recording: positions"):
        Recording.load(bad)
    arrays["positions"] = np.zeros((2, 2))
    np.savez(bad, **arrays)
    with pytest.raises(RecordingError, match="'positions' has shape"):
        Recording.load(bad)


@pytest.mark.parametrize(
    ("member", "shape", "extra", "needle"),
    [
        ("positions", (3000, 1000, 2), False, "inconsistent recording"),
        ("holes", (12_000_000, 2), False, "would expand"),
        ("holes", (12_000_000, 2), True, None),  # an unknown member is never read
    ],
)
def test_crafted_members_are_refused_before_decompressing(
    saved: Path, tmp_path: Path, member: str, shape: tuple[int, ...], extra: bool, needle: str
) -> None:
    bad = tmp_path / "crafted.npz"
    _craft(saved, bad, {member: (shape, "<f8")}, extra=extra)
    assert bad.stat().st_size < 2 << 20
    if needle is None:
        with pytest.raises(RecordingError, match="missing holes"):
            Recording.load(bad)
        return
    with pytest.raises(RecordingError, match=needle):
        Recording.load(bad)


def test_a_4_gb_bomb_is_refused_at_a_small_peak(saved: Path, tmp_path: Path) -> None:
    # positions declared (F, M, 2) with F far beyond len(times): 4.5 GB of zeros in 4 MB.
    bad = tmp_path / "bomb.npz"
    m = Recording.load(saved).n_robots
    frames = int(4.5e9 / (16 * m))
    _craft(saved, bad, {"positions": ((frames, m, 2), "<f8")})
    assert bad.stat().st_size < 8 << 20
    code = textwrap.dedent(
        f"""
        import resource, subprocess, sys
        r = subprocess.run(
            [sys.executable, "-m", "swarmsim", "render", {str(bad)!r}, "--out",
             {str(tmp_path / "x.gif")!r}, "--plot", {str(tmp_path / "x.png")!r}],
            capture_output=True, text=True,
        )
        peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        print(r.returncode, peak)
        sys.stderr.write(r.stderr)
        """
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    rc, peak_kb = map(int, r.stdout.split())
    assert rc == 2
    assert r.stderr.count("\n") == 1 and "bomb.npz" in r.stderr and "Traceback" not in r.stderr
    assert peak_kb < 200 * 1024, f"peak {peak_kb / 1024:.0f} MB"
    print(f"peak RSS of the refused load: {peak_kb / 1024:.1f} MB")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bomb.npz"]
