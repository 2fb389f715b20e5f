"""The soak's picture (PNG): per window, the controller's memory, the p99 latencies and the misses.

Three panels over the run's minutes: controller RSS and traced Python heap [MB]; p99 of the
round trip, the model step and the tick jitter [ms]; deadline misses, frames replaced and
deadman stops per window (counts). A partial last window is drawn hollow.
"""

from __future__ import annotations

from pathlib import Path


def plot_soak(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    windows = result["windows"]
    minutes = [(w["start_s"] + w["seconds"]) / 60 for w in windows]
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), dpi=110, sharex=True)
    ax = axes[0]
    ax.plot(minutes, [w.get("controller_rss_mb") for w in windows], "o-", label="controller RSS")
    ax.set_ylabel("RSS [MB]")
    heap = [w.get("controller_traced_mb") for w in windows]
    if any(v is not None for v in heap):
        twin = ax.twinx()
        twin.plot(minutes, heap, "s--", color="#dd8452", label="traced Python heap")
        twin.set_ylabel("traced heap [MB]")
        twin.legend(loc="lower right", fontsize=8)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    ax = axes[1]
    for key, label in (("rtt_ms", "round trip p99"), ("step_us", "model step p99"), ("jitter", "tick jitter p99")):
        if key == "jitter":
            values = [w["jitter_ms_p99"] for w in windows]
        else:
            scale = 1e-3 if key == "step_us" else 1.0
            values = [None if w[key]["p99"] is None else w[key]["p99"] * scale for w in windows]
        ax.plot(minutes, values, "o-", label=label)
    ax.set_ylabel("p99 [ms]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = axes[2]
    width = 0.25 * (minutes[1] - minutes[0] if len(minutes) > 1 else 1.0)
    for offset, key, label in ((-width, "deadline_misses", "deadline misses"), (0.0, "frames_replaced", "frames replaced"),
                               (width, "deadman_stops", "deadman stops")):
        ax.bar([m + offset for m in minutes], [w[key] or 0 for w in windows], width=width, label=label)
    ax.set_ylabel("per window")
    ax.set_xlabel("minutes")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    m, o = result["machine"], result["overall"]
    fig.suptitle(f"soak: {result['wall_s'] / 60:.1f} min, {o['ticks']} ticks, misses {o['deadline_misses']},"
                 f" jitter p99 {o['jitter_ms_p99']} ms; load average {m['load_average']}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
