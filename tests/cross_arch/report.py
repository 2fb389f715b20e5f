"""The cross-architecture results as Markdown tables, read from their committed data files.

    python -m tests.cross_arch.report [DIR]     # DIR: default docs/results-data/cross_arch
    python -m tests.cross_arch.report --into docs/cross-architecture.md   # between its report markers

Each section says which file it reads; a file that is not there is left out. docs/cross-architecture.md
shows this command's output. The files and what writes them:

``compare.json``, ``cores.json``, ``end_to_end.json``, ``install.json``, ``controller_tests_on_aarch64.json``,
``timings.json``
    ``python -m tests.cross_arch.timed_check --state fresh|warm`` (``make test-arm64`` with the tests
    writing their results)
``compare_before.json``   ``python -m tests.cross_arch.compare --code REV --json ...`` (REV: the controller before the fix)
``end_to_end_before.json``  ``python -m tests.cross_arch.end_to_end --code REV --json ...``
``x86_identity.json``     ``python -m tests.cross_arch.compare --x86-identity REV --json ...``
``ops.json``              ``python -m tests.cross_arch.ops compare X86.npz ARM.npz --json ...``
``recheck.json``          ``python -m simhost recheck --json ...``
``controller_revisions.json``  ``python -m simhost.perf.controller_revisions --before REV --json ...``
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from protocol.helpers.atomic_files import write_text
from protocol.helpers.cli_errors import OneLineParser, run_main
from tests.cross_arch.compare import REPO

DEFAULT = REPO / "docs" / "results-data" / "cross_arch"


def _short(checksum: str) -> str:
    return checksum[:8]


def _sources(sources: dict | None) -> str:
    """The vision's CPU-dependent steps and who computed them: "cv2, cv2" (grey, resize); rule 9 has
    no float grey ("–"); None: a controller without the portable versions, cv2 throughout."""
    if not sources:
        return "cv2 only"
    return f"{sources.get('grey', '–')}, {sources.get('resize', '?')}"


def comparison(result: dict) -> str:
    """Per motor, size and profile: the frames that differ, the checksums, the memory files across."""
    la, lb = (s["label"] for s in result["sides"])
    head = (f"| motor | px | profile | frames | PN bytes ≠ | kWTA winners ≠ | commands ≠ | memory checksum after"
            f" each trial ({la} / {lb}) | memory file of {la} on {lb} / of {lb} on {la} | vision's grey, resize"
            f" ({la} / {lb}) |")
    lines = [head, "|---|---:|---|---:|---:|---:|---:|---|---|---|"]
    for r in result["rows"]:
        sums = "; ".join(f"t{c['trial']} `{_short(c[la])}` {'=' if c[la] == c[lb] else '≠'} `{_short(c[lb])}`"
                         for c in r["checksums"])
        files = r["memory_file"]
        if files is None:
            across = "–"
        else:
            across = " / ".join(
                "same checksum, same next commands" if f["loaded_checksum_agrees"] and f["next_commands_differ"] == 0
                and f["next_checksums_agree"] else
                f"checksum {'=' if f['loaded_checksum_agrees'] else '≠'}, {f['next_commands_differ']} next commands ≠,"
                f" next checksums {'=' if f['next_checksums_agree'] else '≠'}" for f in files.values())
        lines.append(f"| {r['motor']} | {r['size']} | {r['profile']} | {r['frames']} | {r['pn_differ']} |"
                     f" {r['winners_differ']} | {r['commands_differ']} | {sums} | {across} |"
                     f" {_sources(r['vision_sources'][la])} / {_sources(r['vision_sources'][lb])} |")
    verdict = "everything agrees" if result["agree"] else "they differ"
    timing = result.get("timings", {})
    lines.append("")
    lines.append(f"{verdict}; at most {result['frames_per_trial_at_most']} frames a trial, 2 trials;"
                 f" machines: " + ", ".join(f"{k}: {v}" for k, v in result["machines"].items())
                 + (f"; {timing['total_s']:.0f} s" if "total_s" in timing else ""))
    return "\n".join(lines)


def cores(result: dict) -> str:
    """Per emulated core, motor and profile: frames that differ from x86-64, checksums."""
    lines = ["| core (board) | motor | px | profile | frames | PN bytes ≠ | kWTA winners ≠ | commands ≠ |"
             " memory checksums after each trial | vision on the core |", "|---|---|---:|---|---:|---:|---:|---:|---|---|"]
    for r in result["rows"]:
        sources = ", ".join(f"{k}: {v}" for k, v in (r["vision_sources"][r["cpu"]] or {}).items())
        lines.append(f"| {r['cpu']} ({result['cores'].get(r['cpu'], '')}) | {r['motor']} | {r['size']} | {r['profile']} |"
                     f" {r['frames']} | {r['pn_differ']} | {r['winners_differ']} | {r['commands_differ']} |"
                     f" {'the same' if r['checksums_agree'] else 'DIFFER'} | {sources} |")
    lines += ["", f"{'everything agrees' if result['agree'] else 'they differ'}; at most"
              f" {result['frames_per_trial_at_most']} frames a trial, 2 trials; {result['timings']['total_s']:.0f} s"]
    return "\n".join(lines)


def end_to_end(report: dict) -> str:
    lines = [f"{report['motor']} robot, {report['size']} px, `simhost run --connect` (x86-64, pybullet) driven by"
             f" `python -m controller --listen` ({report.get('code', 'this tree')}'s controller) on each machine"
             " over Zenoh on loopback:", "",
             "| controller on | trial | outcome | frames | collisions | path length [m] | SPL | memory checksum |",
             "|---|---:|---|---:|---:|---:|---:|---|"]
    for machine, rows in report["trial_lines"].items():
        for t in rows:
            lines.append(f"| {machine} | {t['trial']} | {t['outcome']} | {t['frames']} | {t['collisions']} |"
                         f" {t.get('path_length', float('nan')):.3f} | {t.get('spl', float('nan')):.3f} |"
                         f" `{_short(str(t.get('learning', {}).get('memory_checksum', t.get('learning', ''))))}` |")
    lines += ["", f"trial lines {'the same' if report['trial_lines_agree'] else 'DIFFER'}", "",
              "| recording replayed (`protocol.replay`) | commands matched | consolidations match | exit |",
              "|---|---:|---|---:|"]
    for what, r in report["replays"].items():
        lines.append(f"| {what} | {r['matched']} / {r['compared']} | {r['consolidations_match']} | {r['exit']} |")
    return "\n".join(lines)


def ops(result: dict) -> str:
    lines = [f"| operation | values | differ | share | max abs difference |", "|---|---:|---:|---:|---:|"]
    for name, row in result["ops"].items():
        lines.append(f"| {name} | {row['values']} | {row['differ']} | {row['share_differ']:.2%} |"
                     f" {row['max_abs_diff']:.3g} |")
    lines += ["", f"{' vs '.join(result['machines'])}; inputs: {', '.join(result['inputs'])}; sizes {result['sizes']} px"]
    return "\n".join(lines)


def install(result: dict) -> str:
    lines = [f"`{result['pip']}`, then under qemu-user {result['python']}, that folder alone on its path:", "",
             "| wheel | version | tags |", "|---|---|---|"]
    lines += [f"| {w['name']} | {w['version']} | {', '.join(w['tags'])} |" for w in result["installed"]]
    lines += ["", "| check | |", "|---|---|"]
    lines += [f"| {name} | {'passed' if ok else 'FAILED'} |" for name, ok in result["checks"].items()]
    return "\n".join(lines)


def timings(data: dict) -> str:
    lines = ["| state | `make test-arm64` | exit | pytest | cache at start | tools at start | environment built in |"
             " load average at start → end | commit |", "|---|---:|---:|---|---|---|---:|---|---|"]
    for state, e in data.items():
        built = e.get("environment") or {}
        built_s = f"{built['built_s']:.0f} s" if state == "fresh" and "built_s" in built else "–"
        load = f"{e['machine_at_start']['load_average']} → {e['machine_at_end']['load_average']}"
        lines.append(f"| {state} | {e['wall_s'] / 60:.1f} min ({e['wall_s']:.0f} s) | {e['exit']} | {e['pytest']} |"
                     f" {e['cache_at_start']} | {e['tools_at_start']} | {built_s} | {load} | `{e['commit'][:12]}` |")
    any_entry = next(iter(data.values()))
    m = any_entry["machine_at_start"]
    lines += ["", f"machine: {m['cpu_model']}, {m['cpu_count']} cores, {m['platform']}, shared"]
    return "\n".join(lines)


def recheck(checks: list[dict]) -> str:
    lines = ["| results directory | lines rerun | identical | differences |", "|---|---:|---:|---|"]
    for c in checks:
        diffs = "; ".join(c.get("differences", [])[:2]) + (" …" if len(c.get("differences", [])) > 2 else "")
        lines.append(f"| {c['directory']} | {c['lines']} | {c['identical']} | {diffs or '–'} |")
    return "\n".join(lines)


def revisions(data: dict) -> str:
    lines = [f"before `{data['before']}`, after {data['after']}, {data['rounds']} rounds taking turns,"
             f" {data['steps']} steps each; load average {data['machine_at_start']['load_average']} →"
             f" {data['machine_at_end']['load_average']}", "",
             "| case | step p50 before → after [µs] | ratio | step p99 before → after [µs] | ratio |"
             " vision p50 before → after [µs] |", "|---|---:|---:|---:|---:|---:|"]
    for case, r in data["cases"].items():
        b, a = r["before"], r["after"]
        lines.append(f"| {case} px | {b['p50_us']:.1f} → {a['p50_us']:.1f} | {r['ratio_p50']:.3f} |"
                     f" {b['p99_us']:.1f} → {a['p99_us']:.1f} | {r['ratio_p99']:.3f} |"
                     f" {b['vision_p50_us']:.1f} → {a['vision_p50_us']:.1f} |")
    lines += ["", "| vision alone (mapping / px) | before [µs] | after [µs] | ratio |", "|---|---:|---:|---:|"]
    for key, r in data["vision_us"].items():
        lines.append(f"| {key} | {r['before']:.1f} | {r['after']:.1f} | {r['ratio']:.3f} |")
    return "\n".join(lines)


SECTIONS = [
    ("compare.json", "This tree's controller, x86-64 against aarch64", comparison),
    ("compare_before.json", "The controller before the fix, x86-64 against aarch64", comparison),
    ("x86_identity.json", "x86-64: the controller before the fix against this tree's", comparison),
    ("cores.json", "The cores of Raspberry Pi boards (qemu CPU models) against x86-64", cores),
    ("end_to_end.json", "End to end across machines", end_to_end),
    ("end_to_end_before.json", "End to end across machines, the controller before the fix", end_to_end),
    ("ops.json", "The vision's operations one by one", ops),
    ("install.json", "The robot's install for aarch64 (deploy/README.md), run there", install),
    ("controller_tests_on_aarch64.json", "The controller's tests on aarch64",
     lambda d: f"`{' '.join(d['tests'])}` under {d['machine']}: {d['summary']} (exit {d['exit']})"),
    ("recheck.json", "`simhost recheck` on x86-64", recheck),
    ("recheck_base_f60aaba_differing_dirs.json", "`simhost recheck` of the two differing directories, on the code"
     " before the fix (f60aaba)", recheck),
    ("controller_revisions.json", "`controller.timing`, before and after, taking turns", revisions),
    ("timings.json", "How long the check takes", timings),
]


def report(folder: Path) -> str:
    parts = []
    for name, title, render in SECTIONS:
        path = folder / name
        if path.exists():
            parts.append(f"### {title}\n\n(`{path.relative_to(REPO) if path.is_relative_to(REPO) else path}`)\n\n"
                         + render(json.loads(path.read_text())))
    return "\n\n".join(parts)


BEGIN, END = "<!-- report: python -m tests.cross_arch.report -->", "<!-- /report -->"


def into(page: Path, text: str) -> None:
    """Replace what stands between the page's report markers with ``text`` (atomically)."""
    content = page.read_text()
    if content.count(BEGIN) != 1 or content.count(END) != 1:
        raise ValueError(f"{page}: expected one {BEGIN} and one {END}")
    head, rest = content.split(BEGIN)
    _, tail = rest.split(END)
    write_text(page, f"{head}{BEGIN}\n\n{text}\n\n{END}{tail}")


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m tests.cross_arch.report", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folder", type=Path, nargs="?", default=DEFAULT)
    p.add_argument("--into", type=Path, default=None, help="write between this page's report markers")
    args = p.parse_args(argv)
    if not args.folder.is_dir():
        print(f"report: {args.folder}: not a folder", file=sys.stderr)
        return 2
    text = report(args.folder.resolve())
    if args.into is None:
        print(text)
        return 0
    try:
        into(args.into, text)
    except (OSError, ValueError) as exc:
        print(f"report: --into: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.into}")
    return 0


if __name__ == "__main__":
    sys.exit(run_main("tests.cross_arch.report", main))
