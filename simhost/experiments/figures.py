"""The evaluation's pictures (PNG), in the shape of the paper's figures; matplotlib only here.

- `plot_fig3`: per robot, SR bars per variant (all and hard episodes), SPL distributions per
  variant (violins, means marked), collisions per variant (box plots, symmetric-log scale:
  zeros stay visible);
- `plot_learning_trials`: Fig. S1, histogram of the trials the full model took;
- `plot_episode`: Fig. 4-like, one episode's trials over the scene (`report.plot_trials`);
- `plot_sweep`: Fig. 5-like, SR and SPL heat maps over σ_ω × b_ω, full model and A2;
- `plot_sense_sweep`: one robot's SR, SPL and collisions against each sense's error (`sense_sweep`).
"""

from __future__ import annotations

from pathlib import Path

from simhost.experiments.summary import VARIANTS, EpisodeSummary


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_fig3(episodes: list[EpisodeSummary], path: Path, title: str = "") -> None:
    plt = _plt()
    robots = sorted({e.motor for e in episodes})
    fig, axes = plt.subplots(len(robots), 3, figsize=(14, 3.8 * len(robots)), dpi=110, squeeze=False)
    x = range(len(VARIANTS))
    for row, robot in zip(axes, robots):
        mine = [e for e in episodes if e.motor == robot]
        hard = [e for e in mine if e.hard]
        ax = row[0]
        for offset, subset, label, colour in ((-0.2, mine, f"all ({len(mine)})", "#4c72b0"),
                                              (0.2, hard, f"hard ({len(hard)})", "#dd8452")):
            sr = [sum(e.picks[v]["success"] for e in subset) / len(subset) if subset else 0 for v in VARIANTS]
            ax.bar([i + offset for i in x], sr, width=0.4, label=label, color=colour)
        ax.set_xticks(list(x), VARIANTS)
        ax.set_ylim(0, 1)
        ax.set_ylabel("success rate")
        ax.set_title(f"{robot}: SR")
        ax.legend(fontsize=7)
        ax = row[1]
        for offset, subset, colour in ((-0.2, mine, "#4c72b0"), (0.2, hard, "#dd8452")):
            if not subset:
                continue
            data = [[e.picks[v]["spl"] for e in subset] for v in VARIANTS]
            parts = ax.violinplot(data, positions=[i + offset for i in x], widths=0.38, showmeans=True,
                                  showextrema=False)
            for body in parts["bodies"]:
                body.set_facecolor(colour)
                body.set_alpha(0.5)
            parts["cmeans"].set_color(colour)
        ax.set_xticks(list(x), VARIANTS)
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel("SPL")
        ax.set_title(f"{robot}: SPL per episode (bars = means)")
        ax = row[2]
        data = [[e.picks[v]["collisions"] for e in mine] for v in VARIANTS]
        ax.boxplot(data, positions=list(x), widths=0.5, showmeans=True)
        ax.set_xticks(list(x), VARIANTS)
        ax.set_yscale("symlog", linthresh=1)
        ax.set_ylim(bottom=0)
        ax.set_ylabel("collisions per trial")
        ax.set_title(f"{robot}: collisions (all episodes)")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path, plt)


def plot_learning_trials(trials: dict, path: Path, max_trials: int = 20) -> None:
    plt = _plt()
    robots = list(trials)
    fig, axes = plt.subplots(1, max(len(robots), 1), figsize=(5 * max(len(robots), 1), 3.4), dpi=110, squeeze=False)
    for ax, robot in zip(axes[0], robots):
        t = trials[robot]
        ax.hist(t["trials"], bins=range(1, max_trials + 2), align="left", rwidth=0.85, color="#55a868")
        ax.set_xlabel("trials taken by the full model")
        ax.set_ylabel("episodes")
        ax.set_title(f"{robot}: mean {t['mean']:.2f}, {t['ended_by_learning']}/{t['n']} ended by learning")
        ax.set_xticks(range(1, max_trials + 1, max(1, max_trials // 10)))
    fig.tight_layout()
    _save(fig, path, plt)


def plot_episode(stored: dict, path: Path, run_name: str | None = None, title: str = "") -> None:
    """Fig. 4-like: the stored trials of `run_name` of one episode (`ResultsLog.paths_of`); None:
    the full model's run ("full", or "OL" when the model learns unconditionally and that is its
    one run, rule V1)."""
    if run_name is None:
        run_name = "full" if "full" in stored["runs"] else "OL"
    from simhost.world.motors import sim_motor
    from simhost.experiments.trial_report import plot_trials
    from simhost.world.scene_ids import load_scene
    from simhost.task.trial import TrialRecord, TrialSpec

    records = []
    for entry in stored["runs"].get(run_name, []):
        spec = TrialSpec(episode_id=stored["episode"], trial=entry["trial"], start=tuple(stored["start"]),
                         goal=tuple(stored["goal"]), success_radius=stored["success_radius"])
        records.append(TrialRecord(spec=spec, outcome=entry["outcome"], path=[tuple(p) for p in entry["path"]],
                                   collision_points=[tuple(p) for p in entry["collision_points"]]))
    plot_trials(load_scene(stored["scene"]), records, path, title=title,
                robot_height=sim_motor(stored["motor"]).shape.height)


def plot_sweep(rows: list[dict], path: Path, title: str = "") -> None:
    plt = _plt()
    sigmas = sorted({r["sigma_omega"] for r in rows})
    biases = sorted({r["bias_omega"] for r in rows})
    at = {(r["sigma_omega"], r["bias_omega"], r["variant"]): r for r in rows}
    variants = [v for v in ("full", "A2") if any(r["variant"] == v for r in rows)]
    fig, axes = plt.subplots(2, len(variants), figsize=(5.2 * len(variants), 7.5), dpi=110, squeeze=False)
    for col, variant in enumerate(variants):
        for row, metric in enumerate(("SR", "SPL")):
            ax = axes[row][col]
            grid = [[(at.get((s, b, variant)) or {}).get(metric) for b in biases] for s in sigmas]
            values = [[float("nan") if v is None else v for v in line] for line in grid]
            image = ax.imshow(values, vmin=0, vmax=1, cmap="viridis", aspect="auto", origin="upper")
            for i, line in enumerate(values):
                for j, v in enumerate(line):
                    if v == v:
                        ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=7,
                                color="white" if v < 0.6 else "black")
            ax.set_xticks(range(len(biases)), [f"{b:+.1f}" for b in biases])
            ax.set_yticks(range(len(sigmas)), [f"{s:g}" for s in sigmas])
            ax.set_xlabel("bias b_ω")
            ax.set_ylabel("noise σ_ω")
            ax.set_title(f"{variant}: {metric}")
            fig.colorbar(image, ax=ax, fraction=0.046)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path, plt)


def plot_sense_sweep(rows: list[dict], path: Path, title: str = "") -> None:
    """A column per sense axis (rows of `sense_sweep.summarise` with a numeric or named value):
    SR and SPL of the first and the last trial, and collisions a trial, against the value."""
    plt = _plt()
    axes_names = [a for a in dict.fromkeys(r["axis"] for r in rows) if a not in ("ideal", "typical", "alone", "all but")]
    fig, axes = plt.subplots(3, len(axes_names), figsize=(2.6 * len(axes_names), 7.2), dpi=110, squeeze=False)
    for col, name in enumerate(axes_names):
        mine = [r for r in rows if r["axis"] == name]
        ticks = [str(r["value"]) for r in mine]
        x = list(range(len(mine)))
        for row, (metrics, label) in enumerate(((("sr_first", "sr_last"), "SR"), (("spl_first", "spl_last"), "SPL"),
                                               (("collisions",), "collisions / trial"))):
            ax = axes[row][col]
            for metric in metrics:
                ys = [float("nan") if r[metric] is None else r[metric] for r in mine]
                ax.plot(x, ys, marker="o", label={"sr_first": "trial 1", "spl_first": "trial 1", "sr_last": "last trial",
                                                  "spl_last": "last trial", "collisions": "all trials"}[metric])
            ax.set_xticks(x, ticks, fontsize=7)
            if row < 2:
                ax.set_ylim(-0.02, 1.02)
            if col == 0:
                ax.set_ylabel(label)
                ax.legend(fontsize=6)
            if row == 2:
                ax.set_xlabel(name, fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path, plt)


def _save(fig, path: Path, plt) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
