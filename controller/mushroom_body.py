"""The mushroom body (MB) as one fixed arena (docs/model.md §4; paper eqs. 1-3,
cited by their LaTeX labels):

    y_t = kWTA(M x_t, k)                              eq:pn-kc, k-winners-take-all
    z_t = W_t y_t / k                                  eq:kc-mbon, MBONs (left, right)
    ΔW_t = −α d_t y_{t−τ_d}ᵀ ⊙ W_{t−τ_d}              eq:learn-depression (the only plasticity)

Implementation notes (each choice is deliberate, see the docstrings below):

- Connectivity M ~ Bernoulli(pn_per_kc / n_pn), binary, drawn once from
  ``np.random.default_rng(seed)`` row by row (KC by KC). KCs are then *numbered in order of
  decreasing fan-in* (stable in draw order). The rows of M are exchangeable, so this is a
  relabelling, not a change of the model; it lets M x be summed "slot by slot": slot s
  holds the s-th synapse of every KC with fan-in > s, and those KCs are a prefix 0..c_s−1.
- The slot-major synapse list is stored as a cv2 remap map (int16 (column, row) pairs into
  the 33×33 PN image, 4 bytes a synapse); ``cv2.remap`` with nearest-neighbour sampling is
  a fast gather (as fast as ``np.take`` here, with half the index memory of intp).
  ``synapses()`` rebuilds (kc, pn) pairs from it for tests.
- PN rates are quantised to 8 bits, q = round(255 x), before M x (signed rates, rule V8:
  q = round(1000 x) + 1000, the offset taken off again per KC; ``quantise_signed``). The KC
  activations are then exact integers, so the kWTA sees real ties as ties and any
  implementation (this one, a dense oracle, a C port) picks the same winners. ``quantise`` is
  public so an oracle can apply the same step.
- kWTA tie rule: the k largest activations win; among KCs with equal activation at the
  threshold, the **lower KC index wins**.
- W_{t−τ_d} in eq:learn-depression is read literally: the weights of the winners of
  y_{t−τ_d} *as they were at frame t−τ_d* (before that frame's own learning). The history
  ring stores, per frame, the winners and W at those winners (the same gather that gives
  z_t, so it costs nothing extra). W is then clamped at 0 to stay in [0, 1] (paper: W_t ∈ [0,1]^{2×N_KC}):
  with α = 1 a learned synapse goes to exactly 0 (a Bloom filter) even if it was already
  depressed in between; with α < 1 each event removes α times the weight the view saw.
- The ledger (STM / ITM / LTM) books the change actually applied, so W_0 − W equals the
  ledger sum (docs/model.md §5).

No method called per frame allocates anything that outlives the call.
"""

from __future__ import annotations

import hashlib
import os

import cv2
import numpy as np

from controller import memory_store
from controller.memory_consolidation import (
    W0_VALUE,
    BestCheckpoint,
    ConsolidationReport,
    MemoryLedger,
    consolidate,
)
from controller.settings import LEFT, RIGHT, AgentSettings
from protocol.helpers.atomic_files import write_atomic

Q_LEVELS = 255  # PN rate quantisation: q = round(255 x) ∈ {0..255}
SIGNED_LEVELS = 1000  # signed PN rates (rule V8): q = round(1000 x) + 1000 ∈ {0..2000}
_ROW = 1024  # width of the remap map (cv2 needs both map sides < 32767)
_DRAW_CHUNK = 1000  # [KCs] rows of M drawn per chunk (bounds the temporary at ~9 MB)

# Settings that shape the arena: a memory file must match them to be loaded.
ARENA_FIELDS = ("n_pn", "n_kc", "pn_per_kc", "k", "seed", "image_side", "keep_best_checkpoint",
                "pn_mapping")


def draw_connectivity(
    n_pn: int, n_kc: int, pn_per_kc: float, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """Draw M ~ Bernoulli(pn_per_kc / n_pn)^{n_kc × n_pn} and relabel KCs by fan-in.

    Returns ``(fan_in, pn_idx)``: fan_in (n_kc,) int32, non-increasing; pn_idx int16, the
    PN indices of KC 0's synapses (ascending), then KC 1's, and so on (CSR without the
    pointer array: offsets = cumsum of fan_in).
    """
    rng = np.random.default_rng(seed)
    p = pn_per_kc / n_pn
    kcs, pns = [], []
    for start in range(0, n_kc, _DRAW_CHUNK):
        rows = min(_DRAW_CHUNK, n_kc - start)
        r, c = np.nonzero(rng.random((rows, n_pn)) < p)
        kcs.append((r + start).astype(np.int32))
        pns.append(c.astype(np.int16))
    kc = np.concatenate(kcs)
    pn = np.concatenate(pns)
    fan_in_draw = np.bincount(kc, minlength=n_kc)
    order = np.argsort(-fan_in_draw, kind="stable")  # new label i ← drawn KC order[i]
    new_label = np.empty(n_kc, np.int64)
    new_label[order] = np.arange(n_kc)
    by_new = np.argsort(new_label[kc], kind="stable")  # keeps PN order within a KC
    return fan_in_draw[order].astype(np.int32), pn[by_new]


def slot_major_map(
    fan_in: np.ndarray, pn_idx: np.ndarray, side: int
) -> tuple[np.ndarray, list[int], list[int]]:
    """Lay the synapses out slot by slot as a cv2 remap map (CV_16SC2: column, row).

    Slot s lists the s-th PN of KCs 0..c_s−1 (c_s = number of KCs with fan-in > s; KCs
    are numbered by decreasing fan-in, so they are a prefix). Returns the map
    (rows, _ROW, 2) int16, the slot lengths c_s and the slot offsets (len + 1).
    """
    max_fan = int(fan_in[0]) if fan_in.size else 0
    slot_len = [int(np.count_nonzero(fan_in > s)) for s in range(max_fan)]
    slot_off = [0]
    for c in slot_len:
        slot_off.append(slot_off[-1] + c)
    n_syn = slot_off[-1]
    starts = np.concatenate(([0], np.cumsum(fan_in)[:-1])).astype(np.int64)
    slot_major = np.empty(n_syn, np.int16)
    for s, c in enumerate(slot_len):
        slot_major[slot_off[s]:slot_off[s + 1]] = pn_idx[starts[:c] + s]
    rows = max(1, -(-n_syn // _ROW))
    coords = np.zeros((rows * _ROW, 2), np.int16)  # padding samples PN 0, never read
    coords[:n_syn, 0] = slot_major % side  # column
    coords[:n_syn, 1] = slot_major // side  # row
    return coords.reshape(rows, _ROW, 2), slot_len, slot_off


def quantise(x: np.ndarray, out: np.ndarray) -> np.ndarray:
    """q = round(255·clip(x, 0, 1)) into integer ``out`` (the PN rate in 8 bits); x is clobbered."""
    np.clip(x, 0.0, 1.0, out=x)
    np.multiply(x, np.float32(Q_LEVELS), out=x)
    np.rint(x, out=x)
    np.copyto(out, x, casting="unsafe")
    return out


def quantise_signed(x: np.ndarray, out: np.ndarray) -> np.ndarray:
    """q = round(1000·clip(x, −1, 1)) + 1000 into integer ``out``; x is clobbered.

    Signed PN rates (the ``signed`` mapping, rule V8) are offset so that the gather stays in
    unsigned integers; ``MushroomBody`` subtracts fan-in × offset from each KC's sum.
    """
    np.clip(x, -1.0, 1.0, out=x)
    np.multiply(x, np.float32(SIGNED_LEVELS), out=x)
    np.rint(x, out=x)
    np.add(x, np.float32(SIGNED_LEVELS), out=x)
    np.copyto(out, x, casting="unsafe")
    return out


def kwta(act: np.ndarray, k: int, scratch: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Exact k-winners-take-all: indices of the k largest ``act``, ascending (eq:pn-kc).

    Tie rule: among equal activations at the threshold the lower KC index wins.
    ``scratch`` (same shape as ``act``, int32) is overwritten; ``out`` (k,) int32 receives
    the winners and is returned. Why int32 scratch: numpy's vectorised selection covers 32-bit
    integers only, so partitioning the uint16 activations themselves would take its slow path.
    """
    n = act.shape[0]
    np.copyto(scratch, act)
    scratch.partition(n - k)
    threshold = scratch[n - k]  # the k-th largest value
    candidates = np.flatnonzero(act >= threshold)  # ascending, at least k of them
    if candidates.size == k:
        out[:] = candidates
        return out
    values = act[candidates]
    above = candidates[values > threshold]
    ties = candidates[values == threshold][: k - above.size]  # lowest indices first
    out[: above.size] = above
    out[above.size:] = ties
    out.sort()
    return out


class MushroomBody:
    """PN → KC → MBON network with depression learning and the memory ledger.

    Per frame: ``observe(x)`` (kWTA code and MBON outputs, stored in the τ_d history), then
    ``learn(side, tau_d)`` for each DAN that fired. Per trial: ``reset_history()`` at the
    start, ``end_trial(...)`` at the end. ``reset_memory()`` returns to W_0.
    """

    def __init__(self, settings: AgentSettings, motor: str = "discrete") -> None:
        """The arena for ``settings`` with its rules filled in for ``motor`` (rule V7: the
        published profile's velocity arena is smaller)."""
        settings = settings.for_motor(motor)
        self.n_pn = settings.n_pn
        self.n_kc = settings.rule("n_kc")
        self.k = settings.rule("k")
        self.alpha = np.float32(settings.alpha)
        self._settings = settings
        side = settings.image_side

        fan_in, pn_idx = draw_connectivity(settings.n_pn, self.n_kc, settings.pn_per_kc,
                                           settings.seed)
        max_fan = int(fan_in[0]) if fan_in.size else 0
        self._map, self._slot_len, self._slot_off = slot_major_map(fan_in, pn_idx, side)
        self.n_synapses = self._slot_off[-1]
        self._signed = settings.rule("pn_mapping") == "signed"
        q_max = 2 * SIGNED_LEVELS if self._signed else Q_LEVELS
        if max_fan * q_max > np.iinfo(np.uint16).max:
            raise ValueError(f"pn_per_kc: a KC got {max_fan} PN inputs; at most "
                             f"{np.iinfo(np.uint16).max // q_max} fit the uint16 activations")
        # uint16 throughout: same-dtype adds are the fast path; sums are exact
        self._gathered = np.zeros(self._map.shape[:2], np.uint16)
        self._gathered_flat = self._gathered.reshape(-1)
        self._x = np.zeros(self.n_pn, np.float32)
        self._q = np.zeros((side, side), np.uint16)
        self._sums = np.zeros(self.n_kc, np.uint16)  # KCs with fan-in 0 stay 0
        if self._signed:  # activation = sum − fan_in · offset, signed
            self._offsets = fan_in.astype(np.int32) * np.int32(SIGNED_LEVELS)
            self.activation = np.zeros(self.n_kc, np.int32)
        else:
            self.activation = self._sums
        self._scratch = np.zeros(self.n_kc, np.int32)  # kwta's partition: fast for int32
        self.connectivity_checksum = hashlib.sha256(
            self._map.tobytes() + np.asarray(self._slot_len, np.int64).tobytes()
        ).hexdigest()

        self.w = np.ones((2, self.n_kc), np.float32)  # W_0 = 1
        self.ledger = MemoryLedger(self.n_kc)
        self.best = BestCheckpoint(self.n_kc) if settings.keep_best_checkpoint else None
        self._policy = settings.rule("consolidation")
        self._pad_history = settings.rule("history_padding")

        self._ring_len = settings.history_length()
        self._ring_winners = np.zeros((self._ring_len, self.k), np.int32)
        self._ring_w = np.zeros((self._ring_len, 2, self.k), np.float32)
        self._frame = -1  # index of the newest frame in this trial's history
        self.z = np.ones(2, np.float32)

    # -- per frame -------------------------------------------------------------------
    def activate(self, x: np.ndarray) -> np.ndarray:
        """KC activations M q (exact integers) for PN rates x; a view.

        x ∈ [0,1]^n_pn, or [−1,1]^n_pn with the ``signed`` PN mapping (rule V8).
        """
        np.copyto(self._x, x)
        (quantise_signed if self._signed else quantise)(self._x, self._q.reshape(-1))
        cv2.remap(self._q, self._map, None, cv2.INTER_NEAREST, dst=self._gathered)
        g = self._gathered_flat
        sums = self._sums
        c0 = self._slot_len[0] if self._slot_len else 0
        np.copyto(sums[:c0], g[:c0])
        for s in range(1, len(self._slot_len)):
            c = self._slot_len[s]
            o = self._slot_off[s]
            np.add(sums[:c], g[o:o + c], out=sums[:c])
        if self._signed:
            np.subtract(sums, self._offsets, out=self.activation, casting="unsafe")
        return self.activation

    def code(self, x: np.ndarray, out: np.ndarray) -> np.ndarray:
        """y as the sorted indices of its k ones (eq:pn-kc), written into ``out`` (k,) int32."""
        return kwta(self.activate(x), self.k, self._scratch, out)

    def observe(self, x: np.ndarray) -> tuple[float, float]:
        """Process one frame: store y_t and W_t at its winners in the history; return z_t.

        z_t = W_t y_t / k (eq:kc-mbon) with the weights before this frame's learning.
        """
        self._frame += 1
        slot = self._frame % self._ring_len
        winners = self.code(x, self._ring_winners[slot])
        w_at = self._ring_w[slot]
        np.take(self.w, winners, axis=1, out=w_at, mode="clip")  # "clip": no buffering
        z_l = float(w_at[LEFT].sum()) / self.k
        z_r = float(w_at[RIGHT].sum()) / self.k
        self.z[LEFT] = z_l
        self.z[RIGHT] = z_r
        return z_l, z_r

    def learn(self, side: int, tau_d: int) -> bool:
        """Depress MBON ``side`` for the view τ_d frames ago (eq:learn-depression); False if none.

        A DAN firing in the first τ_d frames of a trial has no view to learn (the history
        is reset at the trial start) and is ignored — unless ``history_padding`` (rule V4): then
        the views before the trial's first are its first view.
        """
        if tau_d >= self._ring_len:
            raise ValueError(f"tau_d: expected ≤ {self._ring_len - 1}, got {tau_d}")
        past = self._frame - tau_d
        if past < 0:
            if not (self._pad_history and self._frame >= 0):
                return False
            past = 0
        slot = past % self._ring_len
        kcs = self._ring_winners[slot]
        w_then = self._ring_w[slot, side]  # W_{t−τ_d} at the winners of y_{t−τ_d}
        row = self.w[side]
        before = row[kcs]
        after = np.maximum(before - self.alpha * w_then, np.float32(0.0))
        row[kcs] = after
        self.ledger.record(side, kcs, before - after)
        return True

    # -- per trial / episode -----------------------------------------------------------
    def reset_history(self) -> None:
        """Forget the view history (start of a trial: the robot is back at the start)."""
        self._frame = -1

    def reset_memory(self) -> None:
        """W = W_0, ledger and checkpoint empty (start of an episode)."""
        self.w.fill(W0_VALUE)
        self.ledger.reset()
        if self.best is not None:
            self.best.reset()
        self.z.fill(1.0)
        self.reset_history()

    def end_trial(self, trial: int, spl: float) -> ConsolidationReport:
        """Consolidate at the end of trial ``trial`` with its SPL (docs/model.md; eq:ltm-eq:stm)."""
        report = consolidate(self.ledger, self.w, self._policy, trial, spl, self.best)
        self.reset_history()
        return report

    def restore_best_checkpoint(self) -> int | None:
        """CP: set W to the best trial's start weights, all of it as LTM. Returns its trial."""
        if self.best is None or self.best.trial is None:
            return None
        self.w[...] = self.best.weights
        self.ledger.reset()
        np.subtract(W0_VALUE, self.best.weights, out=self.ledger.ltm)
        self.reset_history()
        return self.best.trial

    # -- inspection ----------------------------------------------------------------------
    def synapses(self) -> tuple[np.ndarray, np.ndarray]:
        """(kc, pn) index pairs of every synapse of M, rebuilt from the compact map."""
        coords = self._map.reshape(-1, 2)[: self.n_synapses].astype(np.int64)
        pn = coords[:, 1] * self._q.shape[1] + coords[:, 0]
        kc = np.concatenate([np.arange(c, dtype=np.int64) for c in self._slot_len]) \
            if self._slot_len else np.zeros(0, np.int64)
        return kc, pn

    def arena_nbytes(self) -> int:
        """Bytes of every array the MB holds (connectivity, scratch, W, ledger, ring, CP)."""
        arrays = [self._map, self._gathered, self._x, self._q, self._sums, self._scratch,
                  self.w, self._ring_winners, self._ring_w, self.z]
        if self._signed:
            arrays += [self.activation, self._offsets]
        total = sum(a.nbytes for a in arrays) + self.ledger.nbytes()
        if self.best is not None:
            total += self.best.nbytes()
        return total

    def _memory_arrays(self) -> dict[str, np.ndarray]:
        arrays = {"w": self.w, **self.ledger.arrays(),
                  "spl_previous": np.array([self.ledger.spl_previous], np.float64),
                  "trials": np.array([self.ledger.trials], np.int64)}
        if self.best is not None:
            arrays["best_weights"] = self.best.weights
            arrays["best_trial"] = np.array(
                [-1 if self.best.trial is None else self.best.trial], np.int64)
            arrays["best_spl"] = np.array([self.best.spl], np.float64)
        return arrays

    def memory_checksum(self) -> str:
        """SHA-256 of the memory: W, the ledger, SPL_{k−1}, and the CP checkpoint."""
        return memory_store.arrays_checksum(self._memory_arrays())

    # -- persistence -----------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the memory atomically (the connectivity is re-drawn from the seed on load;
        its checksum is stored to prove it is the same)."""
        meta = {"settings": self._settings.to_mapping(),
                "connectivity_checksum": self.connectivity_checksum}
        write_atomic(path, memory_store.pack(self._memory_arrays(), meta))

    def load(self, path: str | os.PathLike[str]) -> None:
        """Replace the memory with a saved one; ``ValueError`` if it does not fit this MB.

        The view history is cleared, as at a trial start. On error nothing is changed.
        """
        arrays, meta = memory_store.read(path)
        source = os.fspath(path)
        saved = meta.get("settings")
        if not isinstance(saved, dict):
            raise ValueError(f"{source}: settings: missing")
        mine = self._settings.to_mapping()
        for field in ARENA_FIELDS:
            if saved.get(field) != mine[field]:
                raise ValueError(
                    f"{source}: settings.{field}: expected {mine[field]!r}, "
                    f"got {saved.get(field)!r}")
        if meta.get("connectivity_checksum") != self.connectivity_checksum:
            raise ValueError(f"{source}: connectivity_checksum: does not match this MB's "
                             "connectivity (different numpy random generator?)")
        expected = self._memory_arrays()
        for name, ref in expected.items():
            got = arrays.get(name)
            if got is None:
                raise ValueError(f"{source}: {name}: missing")
            if got.dtype != ref.dtype or got.shape != ref.shape:
                raise ValueError(f"{source}: {name}: expected {ref.dtype} {ref.shape}, "
                                 f"got {got.dtype} {got.shape}")
        extra = set(arrays) - set(expected)
        if extra:
            raise ValueError(f"{source}: unexpected arrays {sorted(extra)}")
        for name in ("w", "ltm", "itm", "stm", "ltm_events", "itm_events", "stm_events"):
            target = self.w if name == "w" else getattr(self.ledger, name)
            target[...] = arrays[name]
        self.ledger.spl_previous = float(arrays["spl_previous"][0])
        self.ledger.trials = int(arrays["trials"][0])
        if self.best is not None:
            self.best.weights[...] = arrays["best_weights"]
            trial = int(arrays["best_trial"][0])
            self.best.trial = None if trial < 0 else trial
            self.best.spl = float(arrays["best_spl"][0])
        self.reset_history()
