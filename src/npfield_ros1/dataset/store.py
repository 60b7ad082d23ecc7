"""On-disk layout of a dataset directory and its reader.

Layout (``S`` = submap_size, ``F`` footprints, ``P`` headings per cell, ``D`` directions,
``H`` horizon, ``V = 1 + D*H`` variants: 0 static, then ``1 + d*H + (k-1)``)::

    manifest.json                    config, seed, counts, splits, shard list with sha256
    shard_XXX_submaps.npy   int8    (n, S, S)            static sub-map, values 0..100/-1
    shard_XXX_frames.npy    int8    (n, D, H+1, S, S)    obstacle drawn at step k (k=0: model input)
    shard_XXX_obstacles.npy float32 (n, D, H+1, 4)       obstacle (x, y, heading, speed) [m, rad, m/s], sub-map
                                                         frame (older datasets: 3 columns, read as speed 0.3)
    shard_XXX_theta.npy     float32 (n, S*S, P)          query headings [rad] at cell centres
    shard_XXX_labels.npy    uint16  (n, V, F, S*S, P)    round(J * 65535)
    shard_XXX_windows.npy   int32   (n, 3)               source index, row, col of the window
    stress_{frames,obstacles,labels}.npy                 same for reversed directions (V = D*H),
                                                         for the sub-maps in manifest["stress_ids"]

Query positions are the cell centres ``x = (c + 0.5) * res``, ``y = (r + 0.5) * res`` of cell
index ``i = r * S + c`` in the sub-map frame (origin at the window's lower-left corner).
"""

import hashlib
import json
import os
import shutil
from pathlib import Path

import numpy as np

from npfield_ros1.dataset.errors import DatasetError
from npfield_ros1.dataset.labels import dequantise

FORMAT_VERSION = 1
SHARD_ARRAYS = ("submaps", "frames", "obstacles", "theta", "labels", "windows")
STRESS_ARRAYS = ("frames", "obstacles", "labels")


def shard_file(j: int, name: str) -> str:
    return "shard_%03d_%s.npy" % (j, name)


def stress_file(name: str) -> str:
    return "stress_%s.npy" % name


def manifest_digest(manifest: dict) -> str:
    """sha256 of the manifest without its own digest field (canonical JSON)."""
    body = {k: v for k, v in manifest.items() if k != "manifest_sha256"}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def partial_path(out: Path) -> Path:
    """Where a job writes ``out`` before renaming it into place: hidden, tagged with the pid."""
    return out.parent / (".%s.partial-%d" % (out.name, os.getpid()))


def sweep_stale_partials(out: Path) -> list:
    """Remove the partial outputs for ``out`` left by jobs that are no longer running (a
    SIGKILL, a power cut); those of live jobs stay. Returns the removed paths."""
    removed = []
    prefix = ".%s.partial-" % out.name
    for p in out.parent.glob(prefix + "*") if out.parent.is_dir() else []:
        try:
            pid = int(p.name[len(prefix):])
        except ValueError:
            continue
        if pid != os.getpid() and _alive(pid):
            continue
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink()
        removed.append(p)
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def sha256_file(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 24), b""):
            h.update(chunk)
    return h.hexdigest()


class PotentialDataset:
    """Read-only, memory-mapped view of a generated dataset directory."""

    def __init__(self, root):
        self.root = Path(root)
        mpath = self.root / "manifest.json"
        if not mpath.is_file():
            raise DatasetError("%s: no manifest.json (not a dataset, or an interrupted generation)" % self.root)
        try:
            self.manifest = json.loads(mpath.read_text())
        except json.JSONDecodeError as exc:
            raise DatasetError("%s: manifest is not valid JSON (%s)" % (mpath, exc)) from None
        if self.manifest.get("format_version") != FORMAT_VERSION:
            raise DatasetError("%s: unsupported format_version %r" % (mpath, self.manifest.get("format_version")))
        self.config = self.manifest["config"]
        self.resolution = float(self.config["resolution"])
        self.size = int(self.config["submap_size"])
        self.footprints = self.manifest["footprints"]  # {name: polygon}
        self._shards = self.manifest["shards"]
        self._starts = np.cumsum([0] + [s["count"] for s in self._shards])
        self._cache = {}
        self.stress_ids = list(self.manifest.get("stress_ids", []))
        self._stress_row = {sid: i for i, sid in enumerate(self.stress_ids)}

    def __len__(self) -> int:
        return int(self._starts[-1])

    def _array(self, fname: str) -> np.ndarray:
        if fname not in self._cache:
            path = self.root / fname
            if not path.is_file():
                raise DatasetError("%s: missing dataset file" % path)
            self._cache[fname] = np.load(path, mmap_mode="r")
        return self._cache[fname]

    def _locate(self, i: int):
        if not 0 <= i < len(self):
            raise DatasetError("sub-map index %d out of range [0, %d)" % (i, len(self)))
        j = int(np.searchsorted(self._starts, i, side="right") - 1)
        return j, i - int(self._starts[j])

    def get(self, name: str, i: int) -> np.ndarray:
        """Raw array ``name`` (one of SHARD_ARRAYS) for sub-map ``i``; obstacles always
        come with their speed column (see :meth:`_with_speed`)."""
        j, k = self._locate(i)
        a = self._array(shard_file(j, name))[k]
        return self._with_speed(a) if name == "obstacles" else a

    def _with_speed(self, a: np.ndarray) -> np.ndarray:
        """(..., 3) obstacle states of a dataset written before speeds were sampled gain
        the one speed they all had, obstacle.speed (0.3 m/s unless the recipe said)."""
        if a.shape[-1] == 4:
            return a
        v = float(self.config.get("obstacle", {}).get("speed", 0.3))
        return np.concatenate([a, np.full(a.shape[:-1] + (1,), v, dtype=a.dtype)], -1)

    def labels(self, i: int) -> np.ndarray:
        """(V, F, S*S, P) float32 potentials of sub-map ``i``."""
        return dequantise(self.get("labels", i))

    def stress(self, name: str, i: int, raw: bool = False) -> np.ndarray:
        """Direction-reversal arrays of test sub-map ``i`` (labels dequantised unless ``raw``)."""
        if i not in self._stress_row:
            raise DatasetError("sub-map %d is not in the direction-reversal stress set" % i)
        a = self._array(stress_file(name))[self._stress_row[i]]
        if name == "obstacles":
            return self._with_speed(a)
        return dequantise(a) if name == "labels" and not raw else a

    def split(self, name: str):
        if name == "stress":
            return list(self.stress_ids)
        if name not in self.manifest["splits"]:
            raise DatasetError("unknown split %r (known: %s, stress)" % (name, ", ".join(self.manifest["splits"])))
        return list(self.manifest["splits"][name])

    def cell_centres(self) -> np.ndarray:
        """(S*S, 2) query (x, y) [m] in the sub-map frame, in label order."""
        idx = np.arange(self.size * self.size)
        return np.stack([(idx % self.size + 0.5) * self.resolution, (idx // self.size + 0.5) * self.resolution], 1)

    def verify(self) -> None:
        """Check the manifest against its own sha256, every file against the manifest's,
        and that the folder holds no file the manifest does not list; raise DatasetError."""
        mpath = self.root / "manifest.json"
        if "manifest_sha256" not in self.manifest:
            raise DatasetError("%s: no manifest_sha256 (written by an older version): regenerate the dataset" % mpath)
        if manifest_digest(self.manifest) != self.manifest["manifest_sha256"]:
            raise DatasetError("%s: the manifest itself was modified (its sha256 does not match)" % mpath)
        listed = {"manifest.json"}
        for entry in self._shards + [self.manifest.get("stress", {"files": {}})]:
            listed |= set(entry["files"])
        extra = sorted(str(p.relative_to(self.root)) for p in self.root.rglob("*") if p.is_file()
                       and str(p.relative_to(self.root)) not in listed)
        if extra:
            raise DatasetError("%s: files the manifest does not list: %s" % (self.root, ", ".join(extra[:5])))
        for entry in self._shards + [self.manifest.get("stress", {"files": {}})]:
            for fname, digest in entry["files"].items():
                path = self.root / fname
                if not path.is_file():
                    raise DatasetError("%s: missing dataset file" % path)
                if sha256_file(path) != digest:
                    raise DatasetError("%s: checksum mismatch (corrupted or modified)" % path)
